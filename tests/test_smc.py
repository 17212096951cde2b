"""JointSmc and TaskSmc (control/smc.py) against closed forms.

Joint space, e = q_ref − q, ė = q̇_ref − q̇, s = ė + Λe:
    τ = M(q̈_ref + Λė + k1 s) + τ_sw + τ_ff,   τ_sw moves towards M·k2·sat(s/φ) by ≤ rate·dt per step
On M q̈ = τ − τ_ff this is the reaching law ṡ = −k1 s − k2 sat(s/φ). With k1 = k, k2 = ε, φ = 0:
    s(t) = (|s0| + ε/k)·e^(−kt) − ε/k  (s0 > 0),  zero at  t* = ln(1 + k|s0|/ε)/k.
Adaptive: k2_(k+1) = clip(k2_k + γ|s_k|·dt, k2_min, k2_max).
"""

import math

import numpy as np
import pytest

from legsim.control.base import JointFeedback, JointReference
from legsim.control.smc import JointSmc, SmcGains, TaskSmc, TaskSmcGains, reaching_time
from legsim.core.leg_geometry import LegGeometry
from legsim.task.quadruped.kinematics import leg_fk, leg_jacobian

DT = 1e-3  # [s]
BIG = 1e6  # torque limit that never binds [N·m]


def make_smc(lam, k1, k2, *, phi=0.0, rate=math.inf, inertia=None, **kw) -> JointSmc:
    lam = np.atleast_1d(np.asarray(lam, dtype=float))
    n = len(lam)
    gains = SmcGains(lam=lam, k1=np.broadcast_to(k1, (n,)).astype(float), k2=np.broadcast_to(k2, (n,)).astype(float),
                     boundary_layer=phi, switching_rate_limit=rate, **kw)
    return JointSmc(gains, np.full(n, BIG), DT, np.ones(n) if inertia is None else np.asarray(inertia, float))


def feedback(mass) -> JointFeedback:
    mass = np.atleast_2d(np.asarray(mass, dtype=float))
    fb = JointFeedback.zeros(len(mass))
    fb.mass_matrix[:] = mass
    return fb


def held_run(smc, ref, fb, steps, read) -> np.ndarray:
    """read(smc) after each of ``steps`` steps with ref and fb held fixed."""
    out = np.empty(steps)
    for k in range(steps):
        smc.step(ref, fb, np.zeros(smc.n))
        out[k] = read(smc)
    return out


def double_integrator_step(q, qd, tau, inertia, dt=DT):
    """Exact ZOH of q̈ = τ/J over dt."""
    qdd = tau / inertia
    return q + qd * dt + qdd * dt * dt / 2, qd + qdd * dt


# -- reaching time ------------------------------------------------------------------------------
def test_reaching_time_is_the_closed_form():
    """t* = ln(1 + k|s0|/ε)/k: k = 2, ε = 1, s0 = ±1 -> ln 3 / 2 = 0.549306 s; the closed-form s(t)
    vanishes there; arrays broadcast."""
    assert reaching_time(1.0, 2.0, 1.0) == pytest.approx(math.log(3.0) / 2.0, rel=1e-15)
    assert reaching_time(-1.0, 2.0, 1.0) == pytest.approx(0.5493061443340549, rel=1e-15)
    t = reaching_time(np.array([0.5, 2.0]), np.array([1.0, 4.0]), 0.5)
    np.testing.assert_allclose(t, [math.log(2.0), math.log(17.0) / 4.0], rtol=1e-15)
    s0, k, eps = 2.0, 4.0, 0.5
    assert (s0 + eps / k) * math.exp(-k * t[1]) - eps / k == pytest.approx(0.0, abs=1e-15)


def test_double_integrator_reaches_the_surface_at_the_closed_form_time():
    """q̈ = τ/J, J = 1 kg·m², exact ZOH at 1 ms, exact M in the controller, Λ = 1, k1 = 2, k2 = 1,
    φ = 0, no rate limit; q0 = −1, q̇0 = 0 so s0 = 1. The first sample with s ≤ 0 lies within one
    step of t* = ln(1 + 2)/2 = 0.5493 s; before it s follows (1 + 1/2)e^(−2t) − 1/2 to within one
    step's change of s, (k|s0| + ε)·dt; afterwards it chatters inside |s| ≤ ε·dt."""
    smc = make_smc(1.0, 2.0, 1.0)
    ref, fb, tau_ff = JointReference.zeros(1), feedback(1.0), np.zeros(1)
    q, qd = -1.0, 0.0
    s = np.empty(1000)
    for k in range(len(s)):
        fb.q[0], fb.qd[0] = q, qd
        tau = smc.step(ref, fb, tau_ff)[0]
        s[k] = smc.surface[0]
        q, qd = double_integrator_step(q, qd, tau, 1.0)
    t = np.arange(len(s)) * DT
    reached = int(np.argmax(s <= 0.0))
    t_star = reaching_time(1.0, 2.0, 1.0)
    print(f"\nreaching time: measured {reached * DT:.4f} s (first sample with s <= 0), closed form {t_star:.4f} s")
    assert abs(reached * DT - t_star) <= DT
    closed_form = 1.5 * np.exp(-2.0 * t) - 0.5
    assert np.abs(s[:reached] - closed_form[:reached]).max() <= (2.0 * 1.0 + 1.0) * DT
    assert np.abs(s[reached:]).max() <= 1.0 * DT


def test_equivalent_control_uses_the_full_mass_matrix():
    """τ = M(q̈_ref + Λė + k1 s) + M k2 sat(s/φ) + τ_ff by hand, M = [[2, 0.5], [0.5, 1]],
    Λ = (3, 1), k1 = (4, 2), k2 = (1, 2), φ = 1, e = (0.1, −0.2), ė = (0.2, 0.1), q̈_ref = (1, 0):
    s = (0.5, −0.1), q̈_ref + Λė + k1 s = (3.6, −0.1), k2 sat(s/φ) = (0.5, −0.2),
    M·(4.1, −0.3) = (8.05, 1.75), τ_ff = (0.5, −1) -> τ = (8.55, 0.75)."""
    smc = make_smc([3.0, 1.0], [4.0, 2.0], [1.0, 2.0], phi=1.0)
    ref, fb = JointReference.zeros(2), feedback([[2.0, 0.5], [0.5, 1.0]])
    fb.q[:], fb.qd[:] = [0.3, 0.4], [-0.1, 0.2]
    ref.q[:], ref.qd[:], ref.qdd[:] = fb.q + [0.1, -0.2], fb.qd + [0.2, 0.1], [1.0, 0.0]
    tau = smc.step(ref, fb, np.array([0.5, -1.0]))
    np.testing.assert_allclose(smc.surface, [0.5, -0.1], rtol=1e-12)
    np.testing.assert_allclose(tau, [8.55, 0.75], rtol=1e-12)
    assert smc.error_sq == pytest.approx(0.1**2 + 0.2**2, rel=1e-12)


def test_output_saturates_at_the_torque_limit():
    gains = SmcGains(lam=np.ones(2), k1=np.full(2, 100.0), k2=np.zeros(2), boundary_layer=0.0)
    smc = JointSmc(gains, np.array([3.0, 5.0]), DT, np.ones(2))
    ref, fb = JointReference.zeros(2), feedback(np.eye(2))
    ref.q[:] = [1.0, -1.0]  # s = ±1 -> M·k1·s·... = ±(1 + 100) ≫ limit
    np.testing.assert_array_equal(smc.step(ref, fb, np.zeros(2)), [3.0, -5.0])


# -- rate limiter -------------------------------------------------------------------------------
def test_switching_torque_ramps_at_the_rate_limit():
    """Held s > 0 with M = 2, k2 = 10, φ = 0: target M·k2 = 20 N·m, reached along the ramp
    τ_sw,k = min((k + 1)·50·dt, 20) (default 50 N·m/s), i.e. after 400 steps; reversing s ramps
    it down with the same slope, τ_sw = 20 − (k + 1)·0.05."""
    smc = make_smc(1.0, 0.0, 10.0, rate=SmcGains.switching_rate_limit)
    assert SmcGains.switching_rate_limit == 50.0
    ref, fb = JointReference.zeros(1), feedback(2.0)
    ref.q[0] = 0.1
    up = held_run(smc, ref, fb, 500, lambda c: c.switching_torque[0])
    np.testing.assert_allclose(up, np.minimum((np.arange(500) + 1) * 50.0 * DT, 20.0), rtol=1e-12)
    ref.q[0] = -0.1
    down = held_run(smc, ref, fb, 100, lambda c: c.switching_torque[0])
    np.testing.assert_allclose(down, 20.0 - (np.arange(100) + 1) * 50.0 * DT, rtol=1e-12)


def test_switching_torque_slope_never_exceeds_the_limit_in_closed_loop():
    """Sign switching with k2 = 50 on J = 0.1 (target ±5 N·m flips every few steps): the limiter
    is active (the largest step equals 50·dt) and never exceeded."""
    smc = make_smc(10.0, 5.0, 50.0, rate=50.0)
    ref, fb, tau_ff = JointReference.zeros(1), feedback(0.1), np.zeros(1)
    q, qd = 0.2, 0.0
    tau_sw = np.empty(3000)
    for k in range(len(tau_sw)):
        fb.q[0], fb.qd[0] = q, qd
        q, qd = double_integrator_step(q, qd, smc.step(ref, fb, tau_ff)[0], 0.1)
        tau_sw[k] = smc.switching_torque[0]
    slope = np.abs(np.diff(np.concatenate([[0.0], tau_sw]))) / DT
    assert slope.max() <= 50.0 * (1 + 1e-12)
    assert slope.max() >= 50.0 * (1 - 1e-12)
    assert abs(q) < 0.01  # and it still regulates


# -- adaptive gain ------------------------------------------------------------------------------
def test_adaptive_gain_integrates_gamma_abs_s_and_stays_in_bounds():
    """Held s = 0.1 (e = 0.1, Λ = 1), γ = 100, dt = 1 ms: k2 gains γ|s|dt = 0.01 per step from 5 up
    to k2_max = 50 and stays there: k2 after step k = min(5 + 0.01·(k + 1), 50)."""
    smc = make_smc(1.0, 0.0, 5.0, adaptive=True, gamma=100.0, k2_min=5.0, k2_max=50.0)
    ref, fb = JointReference.zeros(1), feedback(1.0)
    ref.q[0] = 0.1
    k2 = held_run(smc, ref, fb, 5000, lambda c: c.switching_gain[0])
    np.testing.assert_allclose(k2, np.minimum(5.0 + 0.01 * (np.arange(5000) + 1), 50.0), rtol=1e-12)


def test_adaptive_gain_follows_the_integral_in_closed_loop():
    """On a double integrator k2_k = clip(k2_0 + γ·dt·Σ_(i≤k)|s_i|, k2_min, k2_max) with the s the
    controller saw; an initial k2 below k2_min starts at k2_min."""
    smc = make_smc(5.0, 2.0, 1.0, phi=0.05, adaptive=True, gamma=2.0, k2_min=3.0, k2_max=8.0)
    assert smc.switching_gain[0] == 3.0
    ref, fb, tau_ff = JointReference.zeros(1), feedback(1.0), np.zeros(1)
    q, qd = 0.5, 0.0
    s, k2 = np.empty(2000), np.empty(2000)
    for k in range(len(s)):
        fb.q[0], fb.qd[0] = q, qd
        q, qd = double_integrator_step(q, qd, smc.step(ref, fb, tau_ff)[0], 1.0)
        s[k], k2[k] = smc.surface[0], smc.switching_gain[0]
    expected = np.minimum(3.0 + 2.0 * DT * np.cumsum(np.abs(s)), 8.0)
    np.testing.assert_allclose(k2, expected, rtol=1e-12)
    assert 3.5 < k2[-1] < 8.0  # it grew, and the upper bound did not bind here
    smc.reset()
    assert smc.switching_gain[0] == 3.0


# -- linearisation ------------------------------------------------------------------------------
def test_frequency_response_is_the_boundary_layer_linearisation():
    """Inside the boundary layer with the backward-difference velocity, u_k = M[(Λ + a)(e_k −
    e_(k−1))/dt + aΛ e_k], a = k1 + k2/φ. For any finite e sequence U(z) = C(z)·E(z) exactly, so
    the z-transforms of a recorded run agree with frequency_response at z = e^(jω dt)."""
    smc = make_smc([2.0, 5.0], [3.0, 1.0], [4.0, 2.0], phi=100.0, inertia=[0.5, 2.0])
    ref, fb, tau_ff = JointReference.zeros(2), feedback(np.diag([0.5, 2.0])), np.zeros(2)
    rng = np.random.default_rng(1)
    e = np.zeros((40, 2))
    e[1:30] = rng.normal(scale=1e-3, size=(29, 2))
    u = np.empty_like(e)
    for k in range(len(e)):
        fb.q[:] = -e[k]
        fb.qd[:] = -(e[k] - e[k - 1]) / DT if k else 0.0
        u[k] = smc.step(ref, fb, tau_ff)
    assert np.abs(smc.surface).max() < 100.0  # stayed inside the layer
    omega = np.array([1.0, 30.0, 700.0, 3000.0])
    z_inv = np.exp(-1j * omega * DT)
    powers = z_inv[None, :] ** np.arange(len(e))[:, None]
    np.testing.assert_allclose(
        powers.T @ u, (smc.frequency_response(omega) * (powers.T @ e).T).T, rtol=1e-10, atol=1e-14
    )
    a = np.array([3.0 + 4.0 / 100.0, 1.0 + 2.0 / 100.0])
    np.testing.assert_allclose(smc.frequency_response(np.array([0.0]))[:, 0], [0.5, 2.0] * a * [2.0, 5.0])


def test_sign_switching_has_no_linearisation():
    with pytest.raises(ValueError):
        make_smc(1.0, 1.0, 1.0, phi=0.0).frequency_response(np.array([1.0]))


# -- foot space ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def geo():
    return LegGeometry(
        hip_pos_b=np.zeros((4, 3)), side=np.array([1.0, -1.0, 1.0, -1.0]), abad_offset=0.07,
        thigh_length=0.21, shank_length=0.19, foot_radius=0.02,
        q_lower=np.tile([-0.8, -1.6, -2.7], (4, 1)), q_upper=np.tile([0.8, 2.6, -0.5], (4, 1)),
    )


def leg_mass_matrix(seed=0) -> np.ndarray:
    """Block-diagonal SPD joint inertia (12, 12) [kg·m²], coupled inside each leg."""
    rng = np.random.default_rng(seed)
    mass = np.zeros((12, 12))
    for i in range(4):
        a = rng.normal(scale=0.05, size=(3, 3))
        mass[3 * i:3 * i + 3, 3 * i:3 * i + 3] = a @ a.T + np.diag([0.08, 0.06, 0.03])
    return mass


def task_feedback(q, qd, mass, geo) -> JointFeedback:
    fb = JointFeedback(q.copy(), qd.copy(), mass.copy())
    fb.foot_pos_b, fb.foot_jac_b = leg_fk(q.reshape(4, 3), geo), leg_jacobian(q.reshape(4, 3), geo)
    return fb


def test_task_smc_commands_the_reaching_law_foot_acceleration(geo):
    """At q̇ = 0 (so J̇q̇ = 0) the commanded foot acceleration J M_leg⁻¹ (τ − τ_ff)_leg equals
    Λ_x ė_x + k1 s_x + k2 sat(s_x/φ) (Λ_op·(J M⁻¹ Jᵀ) = I up to the damping μ, 1e-6 relative)."""
    lam, k1, k2, phi = np.array([10.0, 20.0, 30.0]), 15.0, 2.0, 0.3
    smc = TaskSmc(TaskSmcGains(lam=lam, k1=k1, k2=k2, boundary_layer=phi, switching_rate_limit=math.inf),
                  np.full(12, BIG), DT)
    mass = leg_mass_matrix()
    q = np.tile([0.1, 0.7, -1.5], 4) + np.random.default_rng(2).normal(scale=0.1, size=12)
    fb = task_feedback(q, np.zeros(12), mass, geo)
    ref = JointReference.zeros(12)
    rng = np.random.default_rng(3)
    error = rng.normal(scale=0.01, size=(4, 3))
    ref.foot_pos_b, ref.foot_vel_b = fb.foot_pos_b + error, rng.normal(scale=0.2, size=(4, 3))
    tau_ff = rng.normal(size=12)
    tau = smc.step(ref, fb, tau_ff)
    s = ref.foot_vel_b + lam * error
    expected = lam * ref.foot_vel_b + k1 * s + k2 * np.clip(s / phi, -1.0, 1.0)
    for i in range(4):
        legs = slice(3 * i, 3 * i + 3)
        accel = fb.foot_jac_b[i] @ np.linalg.solve(mass[legs, legs], (tau - tau_ff)[legs])
        np.testing.assert_allclose(accel, expected[i], rtol=1e-4)
    np.testing.assert_allclose(smc.surface, s, rtol=1e-12)


def test_task_smc_feeds_the_reference_joint_acceleration_through_the_jacobian(geo):
    """With e_x = ė_x = 0 and q̇ = 0 (no switching, J̇q̇ = 0) the commanded foot acceleration is
    J q̈_ref, i.e. τ − τ_ff = Jᵀ Λ_op J q̈_ref = M_leg q̈_ref (J square, μ → 0): the joint-space
    equivalent control of JointSmc."""
    smc = TaskSmc(TaskSmcGains(lam=30.0, k1=20.0, k2=2.0, boundary_layer=0.3, switching_rate_limit=math.inf),
                  np.full(12, BIG), DT)
    mass = leg_mass_matrix(1)
    q = np.tile([0.05, 0.8, -1.6], 4) + np.random.default_rng(4).normal(scale=0.1, size=12)
    fb = task_feedback(q, np.zeros(12), mass, geo)
    ref = JointReference.zeros(12)
    ref.q[:], ref.qdd[:] = q, np.random.default_rng(5).normal(scale=20.0, size=12)
    ref.foot_pos_b, ref.foot_vel_b = fb.foot_pos_b.copy(), np.zeros((4, 3))
    tau = smc.step(ref, fb, np.zeros(12))
    for i in range(4):
        legs = slice(3 * i, 3 * i + 3)
        accel = fb.foot_jac_b[i] @ np.linalg.solve(mass[legs, legs], tau[legs])
        np.testing.assert_allclose(accel, fb.foot_jac_b[i] @ ref.qdd[legs], rtol=1e-4)
        np.testing.assert_allclose(tau[legs], mass[legs, legs] @ ref.qdd[legs], rtol=1e-4)


def test_task_smc_converges_a_foot_error_along_the_sliding_dynamics(geo):
    """Legs q̈ = M⁻¹τ (exact ZOH at 1 ms), a fixed foot target, start at rest a few mm away.
    Inside the layer (|s_x| < φ) the law is ṡ = −a s, a = k1 + k2/φ = 30 1/s, and ė = −Λe + s, so
    with s0 = Λ e0:  e(t) = e0 e^(−Λt) + s0 (e^(−Λt) − e^(−at))/(a − Λ). The run follows it within
    1 % of |e0| (J̇q̇ and the sampling are not in the closed form) and ends below 1e-9 m."""
    lam, k1, k2, phi = 20.0, 20.0, 5.0, 0.5
    smc = TaskSmc(TaskSmcGains(lam=lam, k1=k1, k2=k2, boundary_layer=phi, switching_rate_limit=math.inf),
                  np.full(12, BIG), DT)
    mass = leg_mass_matrix()
    mass_inv = np.linalg.inv(mass)
    q_target = np.tile([0.1, 0.8, -1.6], (4, 1))
    ref = JointReference.zeros(12)
    ref.q[:], ref.foot_pos_b, ref.foot_vel_b = q_target.ravel(), leg_fk(q_target, geo), np.zeros((4, 3))
    q = q_target.ravel() + np.random.default_rng(0).normal(scale=0.005, size=12)
    qd = np.zeros(12)
    errors = np.empty((1000, 4, 3))
    for k in range(len(errors)):
        fb = task_feedback(q, qd, mass, geo)
        errors[k] = ref.foot_pos_b - fb.foot_pos_b
        tau = smc.step(ref, fb, np.zeros(12))
        assert np.abs(smc.surface).max() < phi
        q, qd = double_integrator_step(q, qd, mass_inv @ tau, 1.0)
    t = np.arange(len(errors))[:, None, None] * DT
    e0, a = errors[0], k1 + k2 / phi
    closed_form = e0 * np.exp(-lam * t) + lam * e0 * (np.exp(-lam * t) - np.exp(-a * t)) / (a - lam)
    assert np.abs(errors - closed_form).max() <= 0.01 * np.abs(e0).max()
    assert np.abs(errors[-1]).max() < 1e-9
