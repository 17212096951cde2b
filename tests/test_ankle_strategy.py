"""The biped walker's ankle strategy (task/biped/walker.py, hold_heading_and_ankles), one planner
tick against its law: in single support the stance ankle's (pitch, roll) offsets follow

    θ⁺ = (1 − dt/T_leak)·θ + dt·k_a·(e_x, −e_y),   e = clamp(p_cmd, sole ± (half size − margin)) − p_meas

(a COP behind its target tips the sole toe-down: positive pitch), and in double support they decay
×0.9 per tick; without a measured ZMP (airborne) nothing changes."""

import numpy as np
import pytest

from legsim.task.biped.walker import SOLE_MARGIN_M, hold_heading_and_ankles

DT, GAIN, LEAK = 0.01, 2.0, 0.05  # [s], [rad/(m·s)], [s]
FEET = np.array([[0.10, 0.05, 0.0], [0.0, -0.05, 0.0]])  # left ahead (stance), right behind [m]
HALF = np.array([0.08, 0.045])  # sole half length, half width [m]


def tick(stance, zmp_cmd, zmp_meas, offset, gain=GAIN):
    yaw = np.zeros(2)
    hold_heading_and_ankles(np.array(stance), 0.0, np.array(zmp_cmd), np.array(zmp_meas), FEET, HALF, gain, LEAK,
                            DT, yaw, offset)
    return offset


def test_single_support_follows_the_law_inside_the_sole():
    theta0 = np.array([[0.01, -0.02], [0.0, 0.0]])
    cmd, meas = (0.12, 0.06), (0.10, 0.05)  # COP 2 cm behind and 1 cm right of the command
    offset = tick([True, False], cmd, meas, theta0.copy())
    keep = 1.0 - DT / LEAK
    expected = keep * theta0[0] + DT * GAIN * np.array([cmd[0] - meas[0], -(cmd[1] - meas[1])])
    np.testing.assert_allclose(offset[0], expected, rtol=1e-12)
    assert offset[0, 0] > keep * theta0[0, 0]  # toe-down to move the COP forwards
    np.testing.assert_allclose(offset[1], 0.0)  # the swing leg's stays at zero


def test_target_is_clamped_into_the_stance_sole():
    cmd, meas = (0.50, -0.40), (0.10, 0.05)  # a command far outside the sole
    offset = tick([True, False], cmd, meas, np.zeros((2, 2)))
    reach = HALF - SOLE_MARGIN_M
    target = FEET[0, :2] + np.array([reach[0], -reach[1]])
    np.testing.assert_allclose(offset[0], DT * GAIN * np.array([target[0] - meas[0], -(target[1] - meas[1])]),
                               rtol=1e-12)


def test_double_support_decays_and_airborne_leaves_alone():
    theta0 = np.array([[0.02, 0.01], [-0.03, 0.005]])
    np.testing.assert_allclose(tick([True, True], (0.2, 0.0), (0.0, 0.0), theta0.copy()), 0.9 * theta0, rtol=1e-12)
    np.testing.assert_array_equal(tick([True, False], (0.2, 0.0), (np.nan, np.nan), theta0.copy()), theta0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_offsets_are_bounded(sign):
    """k_a = 1000 on a 6.5 cm clamped error would settle at k_a e T_leak = 3.3 rad: held at ±0.15 rad."""
    offset = np.zeros((2, 2))
    for _ in range(200):
        tick([True, False], (0.10 + sign * 0.5, 0.05), (0.10, 0.05), offset, gain=1000.0)
    assert offset[0, 0] == sign * 0.15
