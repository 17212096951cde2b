"""JointPid (control/pid.py) against closed forms.

The controller, per joint, at call k (dt the controller period):

    e_k = q_ref - q_k
    ẏ_k = a·ẏ_(k-1) + (1 - a)·(q_k - q_(k-1))/dt,   a = exp(-2π f_c dt)   (first call: ẏ stays 0, q stored)
    u_k = kp·e_k + I_k + kd·(qd_ref - ẏ_k) + τ_ff,   τ_k = clip(u_k, ±τ_max)
    I_(k+1) = clip(I_k + ΔI_k, ±I_max)  with ΔI_k = ki·e_k·dt (clamping: 0 while saturated and e·u > 0)
                                         or ΔI_k = (ki·e_k + k_b·(τ_k - u_k))·dt (back-calculation)

Every expected number below is worked out from these formulas by hand, never from the code.
"""

import math

import numpy as np
import pytest

from legsim.control.pid import JointPid, PidGains

DT = 1e-3  # [s] controller period used unless a test says otherwise


def make_pid(kp, ki=None, kd=None, *, cutoff_hz=1e3, integral_limit=1e3, torque_limit=1e3,
             anti_windup="clamping", k_b=10.0, dt=DT) -> JointPid:
    kp = np.asarray(kp, dtype=float)
    zeros = np.zeros_like(kp)
    gains = PidGains(
        kp=kp,
        ki=zeros if ki is None else np.asarray(ki, dtype=float),
        kd=zeros if kd is None else np.asarray(kd, dtype=float),
        derivative_cutoff_hz=cutoff_hz,
        integral_limit=integral_limit,
        torque_limit=torque_limit,
        anti_windup=anti_windup,
        back_calculation_gain=k_b,
    )
    return JointPid(gains, dt)


def f64(*values) -> np.ndarray:
    return np.array(values, dtype=float)


# -- (a) proportional --------------------------------------------------------------------------
def test_pure_p_is_kp_times_error_per_joint_plus_feedforward():
    """τ_j = kp_j·(q_ref_j - q_j) + τ_ff_j with ki = kd = 0, each joint with its own gain.

    kp = (10, 20, 30, 40), e = (0.1, -0.2, 0.05, 0) -> kp·e = (1, -4, 1.5, 0); τ_ff = (0.5, 0, -1, 2).
    Repeated calls give the same torque (no hidden state without ki, kd)."""
    pid = make_pid([10.0, 20.0, 30.0, 40.0])
    q = f64(0.3, -0.1, 1.0, 0.7)
    q_ref = q + f64(0.1, -0.2, 0.05, 0.0)
    tau_ff = f64(0.5, 0.0, -1.0, 2.0)
    qd_ref = f64(1.0, -2.0, 3.0, 4.0)  # no effect with kd = 0
    expected = f64(1.0 + 0.5, -4.0, 1.5 - 1.0, 0.0 + 2.0)
    for _ in range(3):
        tau = pid.step(q_ref, qd_ref, q, tau_ff)
        np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(pid.integral, 0.0)


# -- (b) saturation ----------------------------------------------------------------------------
def test_output_saturates_at_plus_minus_torque_limit():
    """τ = clip(kp·e + τ_ff, ±τ_max), τ_max = 31.5 N·m, kp = 100:
    e = 0.5 -> 50 -> +31.5; e = -0.5 -> -50 -> -31.5; e = 0.2 -> 20 (inside); e = 0.1 with
    τ_ff = 25 -> 35 -> +31.5 (the feed-forward is inside the clip)."""
    pid = make_pid([100.0] * 4, torque_limit=31.5)
    q = np.zeros(4)
    tau = pid.step(f64(0.5, -0.5, 0.2, 0.1), np.zeros(4), q, f64(0.0, 0.0, 0.0, 25.0))
    np.testing.assert_allclose(tau, f64(31.5, -31.5, 20.0, 31.5), rtol=1e-12)


# -- (c) derivative ----------------------------------------------------------------------------
def test_filtered_rate_of_a_ramp_matches_closed_form():
    """q_k = q_0 + r·k·dt. The first call only stores q (ẏ_1 = 0); from then on the backward
    difference is exactly r, so ẏ_k = a·ẏ_(k-1) + (1 - a)·r, i.e.

        ẏ_k = r·(1 - a^(k-1)),   a = exp(-2π f_c dt) = exp(-2π·20·1e-3) ≈ 0.8819.

    q_0 ≠ 0 so that differencing against a zero 'last q' on the first call would show. With
    e = 0 and ki = 0, the torque is the D term alone: τ_k = kd·(qd_ref - ẏ_k)."""
    f_c = 20.0
    a = math.exp(-2.0 * math.pi * f_c * DT)
    r = f64(2.0, -0.5, 0.0)  # [rad/s]
    kd = f64(0.3, 1.2, 2.0)
    qd_ref = f64(0.4, 1.0, -0.7)
    q0 = f64(0.25, -1.0, 0.6)
    pid = make_pid([50.0, 60.0, 70.0], kd=kd, cutoff_hz=f_c)
    for k in range(1, 61):
        q = q0 + r * (k - 1) * DT
        tau = pid.step(q, qd_ref, q, np.zeros(3))  # q_ref = q: no P, no I
        rate_expected = r * (1.0 - a ** (k - 1))
        np.testing.assert_allclose(pid.rate, rate_expected, rtol=1e-9, atol=1e-9, err_msg=f"k={k}")
        np.testing.assert_allclose(tau, kd * (qd_ref - rate_expected), rtol=1e-9, atol=1e-9, err_msg=f"k={k}")
    # after 60 steps the filter has come most of the way: 1 - a^59 ≈ 0.9994
    assert pid.rate[0] == pytest.approx(2.0 * (1.0 - a**59), rel=1e-12)


def test_no_derivative_kick_when_reference_jumps():
    """Derivative on the measurement: with q held still, a jump of q_ref by Δ changes τ by
    kp·Δ only (ẏ stays 0). A derivative on the error would add kd·(1 - a)·Δ/dt ≈ 1.6e4 N·m here."""
    kp, kd = f64(40.0, 40.0), f64(5.0, 5.0)
    pid = make_pid(kp, kd=kd, cutoff_hz=50.0)
    q = f64(0.1, -0.3)
    zeros = np.zeros(2)
    for _ in range(5):
        np.testing.assert_allclose(pid.step(q, zeros, q, zeros), 0.0, atol=1e-12)
    jump = f64(0.5, -0.25)
    for _ in range(3):
        tau = pid.step(q + jump, zeros, q, zeros)
        np.testing.assert_allclose(tau, kp * jump, rtol=1e-12)
        np.testing.assert_array_equal(pid.rate, 0.0)


# -- (d) integral ------------------------------------------------------------------------------
def test_integral_of_constant_error_and_its_limit():
    """I_N = ki·e·N·dt after N calls with a constant error (unsaturated output), and the torque of
    call N uses the integral before it: τ_N = kp·e + ki·e·(N - 1)·dt.
    ki = (2, 5), e = (0.3, -0.4), N = 200, dt = 1 ms -> I = (0.12, -0.4) N·m.
    Then the integrator stops at ±I_max = 0.5 N·m: after 2000 more calls it would be 1.32 and
    -4.4 unclamped."""
    ki, kp = f64(2.0, 5.0), f64(1.0, 3.0)
    pid = make_pid(kp, ki=ki, integral_limit=0.5)
    q = f64(0.0, 0.2)
    e = f64(0.3, -0.4)
    zeros = np.zeros(2)
    n = 200
    for k in range(1, n + 1):
        tau = pid.step(q + e, zeros, q, zeros)
    np.testing.assert_allclose(pid.integral, ki * e * n * DT, rtol=1e-9)
    np.testing.assert_allclose(tau, kp * e + ki * e * (n - 1) * DT, rtol=1e-9)
    for _ in range(2000):
        tau = pid.step(q + e, zeros, q, zeros)
    np.testing.assert_allclose(pid.integral, f64(0.5, -0.5), rtol=1e-12)
    np.testing.assert_allclose(tau, kp * e + f64(0.5, -0.5), rtol=1e-12)


# -- (e) clamping anti-windup ------------------------------------------------------------------
def test_clamping_stops_integrating_while_error_pushes_output_out():
    """kp = 100, ki = 50, τ_max = 31.5, dt = 1 ms.

    Phase 1, e = +0.5 (u = 50 > τ_max, e·u > 0): I stays 0 for 300 calls (without anti-windup
    it would reach ki·e·0.3 s = 7.5 N·m). Joint 2 mirrors it on the negative side (e = -0.5).
    Phase 2, e = -0.1 with τ_ff = 45 (u = -10 + 45 + I ≈ 35 > τ_max: still saturated, but now the
    error pulls the output back): I integrates, I = ki·e·M·dt = -0.5 N·m after M = 100 calls;
    joint 2 mirrored (+0.5).
    Phase 3, e = +0.05 unsaturated (u = 5 + I): I integrates normally, +ki·e·M·dt = +0.25."""
    pid = make_pid([100.0, 100.0], ki=[50.0, 50.0], torque_limit=31.5)
    q, zeros = np.zeros(2), np.zeros(2)
    for _ in range(300):
        tau = pid.step(f64(0.5, -0.5), zeros, q, zeros)
    np.testing.assert_array_equal(pid.integral, 0.0)
    np.testing.assert_allclose(tau, f64(31.5, -31.5))

    for _ in range(100):
        tau = pid.step(f64(-0.1, 0.1), zeros, q, f64(45.0, -45.0))
    np.testing.assert_allclose(tau, f64(31.5, -31.5))  # saturated throughout
    np.testing.assert_allclose(pid.integral, f64(-0.5, 0.5), rtol=1e-9)

    for _ in range(100):
        tau = pid.step(f64(0.05, -0.05), zeros, q, zeros)
    np.testing.assert_allclose(pid.integral, f64(-0.25, 0.25), rtol=1e-9)
    assert np.all(np.abs(tau) < 31.5)


# -- (f) back-calculation ----------------------------------------------------------------------
def test_back_calculation_converges_to_its_fixed_point():
    """Back-calculation, constant error e, no derivative (q still), output saturated at s·τ_max
    (s = ±1):

        İ = ki·e + k_b·(τ - u),   τ = s·τ_max,   u = kp·e + I + τ_ff
        İ = 0  =>  I* = s·τ_max - kp·e - τ_ff + ki·e / k_b.

    It is self-consistent (u* - τ = ki·e/k_b has the sign of s) and, discretely,
    I_(k+1) - I* = (1 - k_b·dt)·(I_k - I*), so I converges with the time constant 1/k_b = 0.1 s.
    ki = 10, k_b = 10, τ_max = 31.5, I_max = 100 (not binding):
      joint 1: kp = 20, e = +1, τ_ff = 0  -> I* =  31.5 - 20     + 1 =  12.5
      joint 2: kp = 15, e = -1, τ_ff = 0  -> I* = -31.5 + 15     - 1 = -17.5
      joint 3: kp = 10, e = +1, τ_ff = 5  -> I* =  31.5 - 10 - 5 + 1 =  17.5
    Clamping instead would stop near τ_max - kp·e - τ_ff (11.5, -16.5, 16.5); no anti-windup would
    run to I_max; a wrong-signed k_b term diverges to I_max."""
    ki, k_b, tau_max = 10.0, 10.0, 31.5
    kp = f64(20.0, 15.0, 10.0)
    e = f64(1.0, -1.0, 1.0)
    tau_ff = f64(0.0, 0.0, 5.0)
    s = np.sign(e)
    expected = s * tau_max - kp * e - tau_ff + ki * e / k_b
    np.testing.assert_allclose(expected, f64(12.5, -17.5, 17.5))
    pid = make_pid(kp, ki=[ki] * 3, torque_limit=tau_max, integral_limit=100.0,
                   anti_windup="back_calculation", k_b=k_b)
    q, zeros = np.zeros(3), np.zeros(3)
    for _ in range(4000):  # 4 s: ~1.2-1.7 s to reach saturation, then > 20 time constants
        tau = pid.step(q + e, zeros, q, tau_ff)
    np.testing.assert_allclose(pid.integral, expected, rtol=1e-9)
    np.testing.assert_allclose(tau, s * tau_max)


# -- (g) tracking error ------------------------------------------------------------------------
def test_error_sq_is_sum_of_squared_errors():
    """error_sq = Σ_j (q_ref_j - q_j)² = 0.1² + 0.2² + 0.3² = 0.14 rad²."""
    pid = make_pid([1.0, 1.0, 1.0])
    q = f64(1.0, 2.0, 3.0)
    pid.step(q + f64(0.1, -0.2, 0.3), np.zeros(3), q, np.zeros(3))
    assert pid.error_sq == pytest.approx(0.14, rel=1e-12)


# -- (h) closed loop ---------------------------------------------------------------------------
J = 1.0  # [kg·m²] plant inertia
KP, KD = 100.0, 6.0  # ωn = √(kp/J) = 10 rad/s, ζ = kd / (2√(kp·J)) = 0.3
CUTOFF_HZ = 1000.0  # τ_f = 1/(2π f_c) ≈ 0.16 ms: kd·τ_f/J ≈ 1e-3, the filter barely changes the loop
DT_LOOP = 1e-4  # [s]
T_END = 1.0  # [s]


def simulate_step_response() -> tuple[np.ndarray, np.ndarray]:
    """J θ̈ = τ from rest, unit step of q_ref at t = 0, PD (ki = 0), semi-implicit Euler:
    ω += τ/J·dt, θ += ω·dt, the controller sampling θ at every step."""
    pid = make_pid([KP], kd=[KD], cutoff_hz=CUTOFF_HZ, dt=DT_LOOP)
    n = round(T_END / DT_LOOP)
    theta, omega = 0.0, 0.0
    q_ref, zero, q = np.ones(1), np.zeros(1), np.zeros(1)
    out = np.empty(n + 1)
    out[0] = theta
    for k in range(n):
        q[0] = theta
        tau = pid.step(q_ref, zero, q, zero)[0]
        omega += tau / J * DT_LOOP
        theta += omega * DT_LOOP
        out[k + 1] = theta
    return np.arange(n + 1) * DT_LOOP, out


def test_pd_step_response_on_unit_inertia():
    """Closed loop J θ̈ = kp·(1 - θ) - kd·θ̇ (derivative on the measurement, qd_ref = 0): a
    second-order system with ωn = √(kp/J) = 10 rad/s and ζ = kd/(2√(kp·J)) = 0.3, so

        overshoot = exp(-ζπ/√(1 - ζ²)) ≈ 0.3723,    peak time t_p = π/(ωn·√(1 - ζ²)) ≈ 0.3293 s.

    The filter (τ_f ≈ 0.16 ms) and the half-sample delay of the backward difference shift these by
    ~0.1 %; 1 % tolerance. Without D the overshoot would be 1, with D of the wrong sign it grows.
    If python-control is importable the simulated response is also compared with the continuous
    closed loop including the filter: Y/R = kp(τ_f s + 1) / (J τ_f s³ + J s² + (kp τ_f + kd) s + kp)."""
    t, theta = simulate_step_response()
    zeta = KD / (2.0 * math.sqrt(KP * J))
    omega_n = math.sqrt(KP / J)
    overshoot_expected = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta**2))
    peak_time_expected = math.pi / (omega_n * math.sqrt(1.0 - zeta**2))
    peak = int(np.argmax(theta))
    assert theta[peak] - 1.0 == pytest.approx(overshoot_expected, rel=0.01)
    assert t[peak] == pytest.approx(peak_time_expected, rel=0.01)
    # the whole trajectory: θ(t) = 1 - e^(-ζ ωn t)·(cos ωd t + ζ/√(1 - ζ²)·sin ωd t), ωd = ωn√(1 - ζ²)
    # (measured max deviation ≈ 7e-4 over 0..1 s)
    omega_d = omega_n * math.sqrt(1.0 - zeta**2)
    analytic = 1.0 - np.exp(-zeta * omega_n * t) * (
        np.cos(omega_d * t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(omega_d * t)
    )
    np.testing.assert_allclose(theta, analytic, atol=2e-3)

    try:
        import control  # optional, not a dependency
    except ImportError:
        return
    tau_f = 1.0 / (2.0 * math.pi * CUTOFF_HZ)
    closed = control.tf([KP * tau_f, KP], [J * tau_f, J, KP * tau_f + KD, KP])
    _, y_ref = control.step_response(closed, T=t)
    y_ref = np.squeeze(np.asarray(y_ref))
    np.testing.assert_allclose(theta, y_ref, atol=1e-3)  # measured ≈ 3.5e-4
    assert theta.max() - 1.0 == pytest.approx(y_ref.max() - 1.0, rel=5e-3)
