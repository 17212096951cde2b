"""Gait schedule, swing trajectory and foot placement (task layer) against their closed forms."""

import numpy as np

from legsim.task.quadruped.gait import GaitParams, is_stance, leg_phase, swing_progress_of
from legsim.task.quadruped.placement import raibert_touchdown
from legsim.task.quadruped.swing import swing_point, swing_velocity

P0 = np.array([[0.10, 0.13, -0.25], [-0.05, -0.13, -0.25]])
P1 = np.array([[0.20, 0.13, -0.22], [0.05, -0.13, -0.25]])


def swing(s, h, v_end, T, derivative=False):
    """Both feet of P0 -> P1 at progress s."""
    f = swing_velocity if derivative else swing_point
    return np.array([f(P0[i], P1[i], float(s), h, v_end, T) for i in range(len(P0))])


def test_trot_moves_diagonal_pairs_together_with_the_duty_factor():
    params = GaitParams(step_frequency_hz=2.0, duty_factor=0.6)
    phases = np.linspace(0.0, 1.0, 1000, endpoint=False)
    stance = np.array(
        [[is_stance(leg_phase(phi, off), params.duty_factor) for off in params.phase_offset] for phi in phases]
    )  # (1000, 4)
    np.testing.assert_array_equal(stance[:, 0], stance[:, 3])  # FL with RR
    np.testing.assert_array_equal(stance[:, 1], stance[:, 2])  # FR with RL
    np.testing.assert_array_equal(stance[:, 0], np.roll(stance[:, 1], 500))  # pairs half a cycle apart
    np.testing.assert_allclose(stance.mean(axis=0), 0.6, atol=1e-3)  # stance fraction = duty factor
    assert params.stance_duration_s == 0.3 and abs(params.swing_duration_s - 0.2) < 1e-12


def test_swing_progress_runs_from_lift_off_to_touch_down():
    """s = (φ - duty) / (1 - duty), clipped to [0, 1]."""
    got = [swing_progress_of(phi, 0.5) for phi in (0.5, 0.75, 0.999999, 0.2)]
    np.testing.assert_allclose(got, [0.0, 0.5, 1.0, 0.0], atol=1e-5)


def test_swing_starts_and_ends_on_its_points_with_the_end_velocity():
    """p(0) = p0, p(1) = p1 and ṗ(0) = ṗ(1) = v_end (ground-relative rest when v_end = -v_body)."""
    v_end = np.array([-0.5, 0.0, 0.0])
    T, h = 0.2, 0.06
    for s_end, expected in ((0.0, P0), (1.0, P1)):
        np.testing.assert_allclose(swing(s_end, h, v_end, T), expected, atol=1e-15)
        np.testing.assert_allclose(swing(s_end, h, v_end, T, derivative=True), np.tile(v_end, (2, 1)), atol=1e-12)


def test_swing_apex_is_step_height_above_the_higher_end():
    """At s = 1/2: c = 1/2, s - c = 0, the height change is complete (u = 1 stepping up) or not
    begun (u = 0 stepping down), lift = h: p_xy = (p0 + p1)_xy / 2, z = max(z0, z1) + h."""
    h, v_end = 0.06, np.array([-0.5, 0.0, 0.0])
    for p0, p1 in ((P0, P1), (P1, P0)):  # foot 0 steps up 3 cm, then down; foot 1 stays level
        apex = np.array([swing_point(p0[i], p1[i], 0.5, h, v_end, 0.2) for i in range(2)])
        np.testing.assert_allclose(apex[:, :2], (p0 + p1)[:, :2] / 2, atol=1e-15)
        np.testing.assert_allclose(apex[:, 2], np.maximum(p0[:, 2], p1[:, 2]) + h, atol=1e-15)


def test_a_step_up_is_climbed_in_the_first_half_of_the_swing():
    """Stepping up by Δz: z(s) ≥ z1 + h (1 - cos 2πs)/2 - (errors of the v_end term, zero here)
    from s = 1/2 on, and the foot never dips below z0 (1 - cos ≥ 0, c(u) ≥ 0)."""
    h, s = 0.06, np.linspace(0.0, 1.0, 201)
    z = np.array([swing_point(P0[0], P1[0], si, h, np.zeros(3), 0.2)[2] for si in s])
    assert z.min() >= P0[0, 2] - 1e-15
    late = s >= 0.5
    np.testing.assert_array_less(P1[0, 2] + h * (1 - np.cos(2 * np.pi * s[late])) / 2 - 1e-12, z[late] + 1e-15)


def test_swing_velocity_is_the_derivative_of_the_position():
    """Central difference in time: ṗ ≈ (p(s + ds) - p(s - ds)) / (2 ds T)."""
    T, h, v_end, ds = 0.25, 0.05, np.array([-0.3, 0.1, 0.0]), 1e-6
    for s in np.linspace(0.05, 0.95, 7):
        numeric = (swing(s + ds, h, v_end, T) - swing(s - ds, h, v_end, T)) / (2 * ds * T)
        np.testing.assert_allclose(swing(s, h, v_end, T, derivative=True), numeric, atol=1e-6)


NOMINAL = np.array([[0.19, 0.13, -0.25], [0.19, -0.13, -0.25], [-0.19, 0.13, -0.25], [-0.19, -0.13, -0.25]])


def test_raibert_centres_the_stance_on_the_nominal_foothold():
    """No velocity error: p_td = p_nom + v·T_st/2, so the foot passes under the hip mid-stance."""
    v = np.array([0.5, 0.0, 0.0])
    td = raibert_touchdown(NOMINAL, v, 0.0, v, 0.0, 0.2, 0.03, 0.5)
    np.testing.assert_allclose(td, NOMINAL + [0.05, 0.0, 0.0], atol=1e-15)


def test_raibert_corrects_velocity_and_yaw_errors():
    """With hip velocities u = v + ω ẑ × p_nom (ω ẑ × (x, y) = ω (-y, x)):
    p_td = p_nom + u_cmd·T/2 + k (u_meas - u_cmd)."""
    omega, omega_meas, T, k = 0.8, 0.5, 0.2, 0.03
    v_cmd, v_meas = np.array([0.2, 0.1, 0.0]), np.array([0.4, 0.0, 0.0])
    td = raibert_touchdown(NOMINAL, v_cmd, omega, v_meas, omega_meas, T, k, 1.0)
    x, y = NOMINAL[:, 0], NOMINAL[:, 1]
    expected = NOMINAL.copy()
    expected[:, 0] += (v_cmd[0] - omega * y) * T / 2 + k * (v_meas[0] - v_cmd[0] - (omega_meas - omega) * y)
    expected[:, 1] += (v_cmd[1] + omega * x) * T / 2 + k * (v_meas[1] - v_cmd[1] + (omega_meas - omega) * x)
    np.testing.assert_allclose(td, expected, atol=1e-15)


def test_raibert_offset_is_bounded():
    td = raibert_touchdown(NOMINAL, np.array([3.0, 0.0, 0.0]), 0.0, np.array([5.0, 0.0, 0.0]), 0.0, 0.2, 0.05, 0.12)
    np.testing.assert_allclose(np.linalg.norm((td - NOMINAL)[:, :2], axis=1), 0.12)
