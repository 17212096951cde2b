"""The stance-force balance QP (task/quadruped/balance_qp.py) against closed forms."""

import numpy as np
import pytest

from legsim.core.constants import GRAVITY
from legsim.task.quadruped.balance_qp import ALPHA, S_DIAG, BalanceController, solve_forces, sway_velocity

MASS = 12.0  # [kg]
FEET = np.array([[0.2, 0.15, -0.25], [0.2, -0.15, -0.25], [-0.2, 0.15, -0.25], [-0.2, -0.15, -0.25]])  # from the COM [m]


def test_standing_forces_carry_the_weight_in_equal_shares():
    """Four feet symmetric about the COM, b = (0, 0, m g, 0, 0, 0): by symmetry f_i = (0, 0, x)
    and the cost s_z (4x − m g)² + 4 α x² is least at x = s_z m g / (4 s_z + α); Σ f_z = 4x."""
    weight = MASS * GRAVITY
    forces = solve_forces(FEET, np.array([0.0, 0.0, weight, 0.0, 0.0, 0.0]), mu=0.7)
    share = S_DIAG[2] * weight / (4 * S_DIAG[2] + ALPHA)
    np.testing.assert_allclose(forces[:, 2], share, rtol=1e-6)
    np.testing.assert_allclose(forces[:, :2], 0.0, atol=1e-6)
    assert 1.0 - forces[:, 2].sum() / weight == pytest.approx(ALPHA / (4 * S_DIAG[2] + ALPHA), rel=1e-4)


def test_two_feet_share_by_the_lever_rule():
    """Two feet (a trot's diagonal) at ±r about the COM, weight only: the moment balance
    Σ (p_i × f_i) = 0 with Σ f_z = m g gives equal shares m g / 2 (α aside), and a COM nearer one
    foot (feet at x = a, −b) gives f_a / f_b = b / a."""
    weight = MASS * GRAVITY
    feet = np.array([[0.1, 0.0, -0.25], [-0.3, 0.0, -0.25]])
    forces = solve_forces(feet, np.array([0.0, 0.0, weight, 0.0, 0.0, 0.0]), mu=0.7, alpha=1e-9)
    assert forces[:, 2].sum() == pytest.approx(weight, rel=1e-5)
    assert forces[0, 2] / forces[1, 2] == pytest.approx(0.3 / 0.1, rel=1e-4)


def test_a_lateral_push_stays_inside_the_friction_pyramid():
    """A commanded lateral force of m g (beyond μ' m g = 0.5 m g): every foot ends on its pyramid
    |f_y| ≤ μ' f_z, and the total lateral force is μ' Σ f_z (the QP gives all friction it may)."""
    weight, mu = MASS * GRAVITY, 0.5
    forces = solve_forces(FEET, np.array([0.0, weight, weight, 0.0, 0.0, 0.0]), mu=mu)
    assert np.all(np.abs(forces[:, 1]) <= mu * forces[:, 2] + 1e-6)
    assert np.all(np.abs(forces[:, 0]) <= mu * forces[:, 2] + 1e-6)
    assert forces[:, 1].sum() == pytest.approx(mu * forces[:, 2].sum(), rel=1e-3)


def test_the_controller_asks_for_the_weight_at_rest_and_pushes_toward_the_command():
    """At the target height, level and at rest: b = (0, 0, m g, 0, 0, 0); 0.1 m/s below a 0.5
    m/s command: b_x = m K_v (0.1), which the four feet deliver, the rear ones pushing more to
    balance the pitch moment of f_x applied 0.25 m below the COM."""
    ctrl = BalanceController(MASS, np.diag([0.1, 0.3, 0.3]), mu_static=1.2, height_m=0.25)
    rot, zero = np.eye(3), np.zeros(3)
    wrench = ctrl.desired_wrench(rot, zero, zero, 0.25, zero, 0.0, zero)
    np.testing.assert_allclose(wrench, [0, 0, MASS * GRAVITY, 0, 0, 0], atol=1e-12)
    wrench = ctrl.desired_wrench(rot, zero, zero, 0.25, np.array([0.4, 0, 0]), 0.0, np.array([0.5, 0, 0]))
    assert wrench[0] == pytest.approx(MASS * ctrl.gains.velocity * 0.1)
    forces = ctrl.forces(np.ones(4, dtype=bool), FEET, zero, wrench)
    assert forces[:, 0].sum() == pytest.approx(wrench[0], rel=1e-3)
    assert forces[:, 2].sum() == pytest.approx(MASS * GRAVITY, rel=1e-3)
    front, rear = forces[:2, 2].sum(), forces[2:, 2].sum()  # Σ f_x·0.25 = (rear − front)·0.2
    assert (rear - front) * 0.2 == pytest.approx(forces[:, 0].sum() * 0.25, rel=1e-2)
    swing = ctrl.forces(np.array([True, False, False, True]), FEET, zero, wrench)
    np.testing.assert_allclose(swing[[1, 2]], 0.0)  # swing feet carry nothing


def test_the_pace_sway_is_over_each_support_pair_at_its_mid_stance():
    """y = A cos(2π(φ − φ_L)), φ_L = duty/2 − offset_L: v_y = 0 at φ_L (the trunk at its left
    extreme) and half a cycle later (right); integrating v_y over a cycle at f gives back 2A
    peak to peak and no drift."""
    duty, offset, f, amp = 0.55, 0.0, 4.5, 0.01
    assert sway_velocity(duty / 2, offset, duty, f, amp) == pytest.approx(0.0, abs=1e-12)
    assert sway_velocity(duty / 2 + 0.5, offset, duty, f, amp) == pytest.approx(0.0, abs=1e-12)
    phases = np.linspace(duty / 2, duty / 2 + 1.0, 2001)
    v = np.array([sway_velocity(p, offset, duty, f, amp) for p in phases])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(phases) / f)])
    assert y.max() - y.min() == pytest.approx(2 * amp, rel=1e-4)
    assert y[-1] == pytest.approx(0.0, abs=1e-9)
    assert y.argmin() == pytest.approx(1000, abs=1)  # the right extreme half a cycle on
