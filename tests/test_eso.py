"""LinearEso and Ladrc (control/eso.py) against closed forms.

Observer for ẍ = b0·u + f, f constant: continuous gains L = (3ω0, 3ω0², ω0³) give
det(sI − (A − LC)) = (s + ω0)³ = s³ + 3ω0 s² + 3ω0² s + ω0³. For an estimation error that starts
as e(0) = (0, 0, d) (a disturbance step d) the continuous error of f is

    e3(t)/d = e^(−ω0 t)·(1 + ω0 t + (ω0 t)²/2),

which first stays below 1 % at ω0 t = 8.406 (at ω0 t = 5 it is still 12.5 %). The discrete
observer's error obeys e_k = (I − L_d C)Φ e_(k−1) with the triple eigenvalue p = e^(−ω0 dt):
characteristic polynomial (z − p)³ = z³ − 3p z² + 3p² z − p³.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from legsim.control.base import JointFeedback, JointReference
from legsim.control.eso import (
    Ladrc,
    LinearEso,
    equivalent_pid_gains,
    eso_characteristic_polynomial,
    eso_gains,
)

DT = 1e-3  # [s]


def closed_form_f_error(x):
    """e3/d at ω0·t = x."""
    return np.exp(-x) * (1.0 + x + x * x / 2.0)


def plant_step(x, xd, u, b0, f, dt=DT):
    """Exact ZOH of ẍ = b0·u + f over dt."""
    xdd = b0 * u + f
    return x + xd * dt + xdd * dt * dt / 2, xd + xdd * dt


def test_continuous_characteristic_polynomial_is_s_plus_omega0_cubed():
    omega0 = 50.0
    assert eso_gains(omega0) == (150.0, 7500.0, 125000.0)
    np.testing.assert_allclose(eso_characteristic_polynomial(omega0), [1.0, 150.0, 7500.0, 125000.0], rtol=1e-12)
    np.testing.assert_allclose(eso_characteristic_polynomial(7.0), [1.0, 21.0, 147.0, 343.0], rtol=1e-12)


def test_discrete_error_dynamics_have_the_triple_pole_exp_minus_omega0_dt():
    """Per channel (ω0 = 50, 200 rad/s): coefficients of det(zI − (I − L_d C)Φ) are
    (1, −3p, 3p², −p³), p = e^(−ω0 dt)."""
    eso = LinearEso(np.array([50.0, 200.0]), np.array([1.0, 3.0]), DT, 2)
    for j, omega0 in enumerate([50.0, 200.0]):
        p = math.exp(-omega0 * DT)
        np.testing.assert_allclose(np.poly(eso.error_matrix()[j]), [1.0, -3 * p, 3 * p * p, -p**3], rtol=1e-9, atol=1e-12)


def test_disturbance_step_estimate_follows_the_triple_pole_closed_form():
    """A double integrator (b0 = 20) driven by an arbitrary input u; f = d = 3 steps on at t = 0
    while the observer starts at rest at y0. Then e(0) = (0, 0, d) and, the observer being exact
    for the sampled plant, its f error tracks d·e^(−ω0t)(1 + ω0t + (ω0t)²/2) within 1 % of d at
    every sample (ω0 = 50 rad/s, ω0·dt = 0.05), and enters the 1 % band for good within one
    sample of the closed-form ω0 t = 8.406."""
    omega0, b0, d = 50.0, 20.0, 3.0
    eso = LinearEso(omega0, np.array([b0]), DT, 1)
    x, xd = 0.2, 0.0
    eso.reset(np.array([x]))
    steps = int(30.0 / omega0 / DT)
    error = np.empty(steps)
    for k in range(steps):
        error[k] = d - eso.disturbance[0]
        u = 0.1 * math.sin(7.0 * k * DT)
        x, xd = plant_step(x, xd, u, b0, d)
        eso.update(np.array([x]), np.array([u]))
    x_samples = omega0 * DT * np.arange(steps)
    assert np.abs(error / d - closed_form_f_error(x_samples)).max() < 0.01
    settle_closed_form = brentq(lambda x: closed_form_f_error(x) - 0.01, 5.0, 15.0)
    settle_discrete = omega0 * DT * (np.nonzero(np.abs(error) > 0.01 * d)[0][-1] + 1)
    print(f"\nESO 1 % time: discrete ω0·t = {settle_discrete:.3f}, closed form {settle_closed_form:.3f} "
          f"(t = {settle_closed_form / omega0 * 1e3:.1f} ms at ω0 = {omega0:g}); "
          f"error at t = 5/ω0: {closed_form_f_error(5.0):.4f}·d (closed form)")
    assert settle_closed_form == pytest.approx(8.406, abs=1e-3)
    assert closed_form_f_error(5.0) == pytest.approx(0.1247, abs=1e-4)
    assert abs(settle_discrete - settle_closed_form) <= omega0 * DT


def test_velocity_of_a_ramp_is_estimated_without_bias():
    """y = v·t with u = 0, f = 0: after 40/ω0 the estimates are (v·t, v, 0) to 1e-9 — no lag or
    bias from sampling (the exact-ZOH prediction reproduces the sampled plant)."""
    omega0, v = 200.0, 1.5
    eso = LinearEso(omega0, np.array([1.0]), DT, 1)
    eso.reset(np.zeros(1))
    steps = int(40.0 / omega0 / DT)
    for k in range(1, steps + 1):
        eso.update(np.array([v * k * DT]), np.zeros(1))
    assert eso.position[0] == pytest.approx(v * steps * DT, abs=1e-9)
    assert eso.velocity[0] == pytest.approx(v, abs=1e-9)
    assert eso.disturbance[0] == pytest.approx(0.0, abs=1e-9)


def make_ladrc(wc=20.0, inertia=0.05, **kw) -> Ladrc:
    return Ladrc(bandwidth_rad_s=np.array([wc]), b0=np.array([1.0 / inertia]), torque_limit=np.array([1e6]), dt=DT, **kw)


def test_ladrc_tracks_a_step_with_zero_steady_state_error_under_a_constant_disturbance():
    """J q̈ = τ − b + d with J = 0.05 kg·m² (b0 = 1/J exact), an unknown load d = 2 N·m, a model
    bias b = 3 N·m that τ_ff = b cancels; step r = 0.1 rad; ωc = 20, ω0 = 4ωc = 80 rad/s. After 2 s
    q = r to 1e-9 rad and z3 = d/J: τ_ff is not counted twice (the observer sees τ − τ_ff)."""
    inertia, load, bias = 0.05, 2.0, 3.0
    ladrc = make_ladrc(20.0, inertia)
    assert ladrc.observer.omega0[0] == 80.0
    ref, fb, tau_ff = JointReference.zeros(1), JointFeedback.zeros(1), np.array([bias])
    ref.q[0] = 0.1
    q, qd = 0.0, 0.0
    for _ in range(2000):
        fb.q[0] = q
        tau = ladrc.step(ref, fb, tau_ff)[0]
        q, qd = plant_step(q, qd, tau - bias + load, 1.0 / inertia, 0.0)
    assert q == pytest.approx(0.1, abs=1e-9)
    assert qd == pytest.approx(0.0, abs=1e-8)
    assert ladrc.observer.disturbance[0] == pytest.approx(load / inertia, rel=1e-8)
    assert ladrc.error_sq == pytest.approx((0.1 - fb.q[0]) ** 2, abs=1e-20)


def _assert_run_matches_transfer_function(ladrc, seed: int) -> None:
    """Record u for y = −e with a finite random e (r = 0) and check Σ u_k z^(−k) = C(z)·Σ e_k z^(−k)
    at |z| = 1.05, where the 4000-sample truncation of the (integrating) response is negligible."""
    ref, fb, tau_ff = JointReference.zeros(1), JointFeedback.zeros(1), np.zeros(1)
    e = np.zeros(4000)
    e[1:20] = np.random.default_rng(seed).normal(scale=1e-3, size=19)
    u = np.empty_like(e)
    for k in range(len(e)):
        fb.q[0] = -e[k]
        u[k] = ladrc.step(ref, fb, tau_ff)[0]
    z = 1.05 * np.exp(1j * np.array([1e-3, 0.1, 1.0, 3.0]))
    powers = z[None, :] ** -np.arange(len(e))[:, None]
    np.testing.assert_allclose(powers.T @ u, ladrc.transfer_function(z)[0] * (powers.T @ e), rtol=1e-9)


def test_ladrc_transfer_function_matches_the_implemented_controller():
    """The derived C(z) = K z(zI − G)⁻¹L_d / (1 + K(zI − G)⁻¹H) against a recorded run with r = 0
    and y = −e for a finite random e: Σ u_k z^(−k) = C(z)·Σ e_k z^(−k), evaluated at |z| = 1.05
    where the 4000-sample truncation of the (integrating) response is negligible."""
    ladrc = make_ladrc(20.0, 0.05, observer_bandwidth_rad_s=np.array([60.0]))
    _assert_run_matches_transfer_function(ladrc, seed=0)
    omega = np.array([5.0, 500.0])
    np.testing.assert_allclose(ladrc.frequency_response(omega), ladrc.transfer_function(np.exp(1j * omega * DT)))


@pytest.mark.parametrize("wc_hz, w0_hz", [(8.0, 40.0), (1.5, 120.0)])
def test_equivalent_pid_gains_are_the_low_frequency_expansion_of_the_controller(wc_hz, w0_hz):
    """s·C(s) = K_I + K_P s + K_D s² + O(s³): fit that polynomial (degree 5) to jω·C(jω) of the
    implemented controller at a fine sample period (dt = 10 µs, so the discrete C is the
    continuous one to < 0.1 %) for ω ≤ ωc/2. For ω0/ωc = 80 the leading-order forms
    K_P ≈ 2ωcω0/(3b0), K_I ≈ ωc²ω0/(3b0), K_D ≈ ω0/(3b0) hold to 5 %."""
    wc, w0, inertia = 2 * np.pi * wc_hz, 2 * np.pi * w0_hz, 0.021
    ladrc = Ladrc(np.array([wc]), np.array([1.0 / inertia]), np.array([1e6]), 1e-5, np.array([w0]))
    k_p, k_i, k_d = equivalent_pid_gains(wc, w0, 1.0 / inertia)
    omega = np.linspace(0.05, 0.5, 12) * wc
    s = 1j * omega
    fit = np.linalg.lstsq(s[:, None] ** np.arange(6), s * ladrc.frequency_response(omega)[0], rcond=None)[0]
    np.testing.assert_allclose(fit[:3].real, (k_i, k_p, k_d), rtol=2e-3)
    if w0_hz / wc_hz > 50:
        leading = (2 * wc * w0 / 3 * inertia, wc**2 * w0 / 3 * inertia, w0 / 3 * inertia)
        np.testing.assert_allclose((k_p, k_i, k_d), leading, rtol=0.05)


def test_ladrc_with_input_delay_matches_its_transfer_function_and_rejects_a_delayed_load():
    """input_delay_steps = D: the ESO is told u_(k−1−D). (1) The state-space C(z) against a
    recorded run (as for D = 0). (2) On J q̈ = τ(k−D) + d — the command reaching the plant D
    steps late — the observer model is exact again: after 3 s q = r and z3 = d/J to 1e-6."""
    delay = 3
    ladrc = make_ladrc(20.0, 0.05, observer_bandwidth_rad_s=np.array([60.0]), input_delay_steps=delay)
    assert ladrc.parameters()["input_delay_steps"] == delay
    _assert_run_matches_transfer_function(ladrc, seed=1)

    inertia, load = 0.05, 2.0
    ladrc = make_ladrc(20.0, inertia, observer_bandwidth_rad_s=np.array([200.0]), input_delay_steps=delay)
    ref, fb, tau_ff = JointReference.zeros(1), JointFeedback.zeros(1), np.zeros(1)
    ref.q[0] = 0.1
    q, qd, pending = 0.0, 0.0, [0.0] * delay
    for _ in range(3000):
        fb.q[0] = q
        pending.append(ladrc.step(ref, fb, tau_ff)[0])
        q, qd = plant_step(q, qd, pending.pop(0) + load, 1.0 / inertia, 0.0)
    assert q == pytest.approx(0.1, abs=1e-6)
    assert ladrc.observer.disturbance[0] == pytest.approx(load / inertia, rel=1e-6)
    with pytest.raises(ValueError):
        make_ladrc(input_delay_steps=-1)
