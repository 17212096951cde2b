"""Delay compensation (control/delay.py) against closed forms.

Plant per joint: J q̈ = τ (- g), discretised by zero-order hold over dt (exact):

    x = (q, q̇),  x_(k+1) = A x_k + B u_k,  A = [[1, dt], [0, 1]],  B = [dt²/(2J), dt/J]
    with viscous damping b: A = [[1, (J/b)(1 - e)], [0, e]], B = [(dt - (J/b)(1 - e))/b, (1 - e)/b],
    e = exp(-b dt/J);  transfer function (b = 0) P(z) = dt²(z + 1) / (2J (z - 1)²)

Smith predictor: y_c,k = y_k + ŷ_k - ŷ_(k-d). With an exact model the controller sees the
undelayed output, so the loop is the delay-free loop and its measured output is the delay-free
output shifted by d steps: y_meas,k = y_free,(k-d) (0 for k < d).

PhaseLead H(z) = (1 - a) z/(z - a):  arg H(e^(jθ)) = θ - atan2(sin θ, cos θ - a),
|H| = (1 - a)/√(1 - 2a cos θ + a²), θ = ω dt.
"""

import math

import numpy as np
import pytest

from legsim.control.base import JointController, JointFeedback, JointReference
from legsim.control.delay import (
    ConstantVelocityPredictor,
    DelayCompensatedController,
    PhaseLead,
    SmithPredictor,
)
from legsim.control.shaping import FirstOrderLag

DT = 1e-3  # [s]
INERTIA = np.array([0.05, 0.2])  # [kg·m²]
OMEGA_N, ZETA = 2.0 * math.pi * 5.0, 0.7  # delay-free design: 5 Hz, damping ratio 0.7
KP, KD = INERTIA * OMEGA_N**2, 2.0 * ZETA * OMEGA_N * INERTIA  # [N·m/rad], [N·m·s/rad]
Q_REF = np.array([0.3, -0.5])  # [rad] step reference


class DifferencePD(JointController):
    """Test-local PD, derivative by backward difference of the fed-back q (so it sees only q):
    u_k = kp·(q_ref - q_k) - kd·(q_k - q_(k-1))/dt + τ_ff (q_(-1) = q_0), τ = clip(u, ±τ_max).
    e -> u: kp + kd·(1 - z⁻¹)/dt."""

    def __init__(self, kp, kd, dt=DT, torque_limit=1e6):
        kp = np.asarray(kp, dtype=float)
        super().__init__(np.full(len(kp), torque_limit), dt)
        self.kp, self.kd = kp, np.asarray(kd, dtype=float)
        self.last_q = np.zeros(len(kp))
        self.started = False

    def reset(self):
        self.started = False

    def step(self, ref, fb, tau_ff):
        if not self.started:
            self.last_q[:], self.started = fb.q, True
        u = self.kp * (ref.q - fb.q) - self.kd * (fb.q - self.last_q) / self.dt + tau_ff
        self.last_q[:] = fb.q
        self.error_sq = float(np.sum((ref.q - fb.q) ** 2))
        self.torque[:] = np.clip(u, -self.torque_limit, self.torque_limit)
        return self.torque

    def frequency_response(self, omega_rad_s):
        z = np.exp(1j * np.atleast_1d(omega_rad_s) * self.dt)
        return self.kp[:, None] + self.kd[:, None] * (1.0 - 1.0 / z) / self.dt


def zoh_double_integrator(inertia, dt):
    """A (n, 2, 2), B (n, 2) of the closed form above (b = 0)."""
    a = np.broadcast_to(np.array([[1.0, dt], [0.0, 1.0]]), (len(inertia), 2, 2))
    return a, np.stack([dt**2 / (2.0 * inertia), dt / inertia], axis=1)


def run_loop(controller, delay_steps, where="output", n_steps=1500, gravity=0.0, tau_ff=0.0):
    """Closed loop on the plant J q̈ = τ - gravity, from rest at q = 0, with a delay of
    delay_steps on the measured output (where="output") or on the applied torque ("input").
    Returns y_true (N, n), y_meas (N, n) [rad]."""
    n = len(INERTIA)
    a, b = zoh_double_integrator(INERTIA, DT)
    x = np.zeros((n, 2))
    ref, fb = JointReference.zeros(n), JointFeedback.zeros(n)
    ref.q[:] = Q_REF
    feedforward = np.full(n, tau_ff)
    y_queue, u_queue = [np.zeros(n)] * delay_steps, [np.zeros(n)] * delay_steps
    y_true, y_meas = [], []
    for _ in range(n_steps):
        y_true.append(x[:, 0].copy())
        if where == "output":
            y_queue.append(y_true[-1])
            fb.q[:] = y_queue.pop(0)
        else:
            fb.q[:] = y_true[-1]
        y_meas.append(fb.q.copy())
        u = controller.step(ref, fb, feedforward).copy()
        if where == "input":
            u_queue.append(u)
            u = u_queue.pop(0)
        x = np.einsum("nij,nj->ni", a, x) + b * (u - gravity)[:, None]
    return np.array(y_true), np.array(y_meas)


def overshoot(y):
    """max(y/q_ref) - 1 per joint."""
    return np.max(y / Q_REF, axis=0) - 1.0


# -- the plant model --------------------------------------------------------------------------
def test_double_integrator_model_is_the_exact_zoh():
    """b = 0: A = [[1, dt], [0, 1]], B = [dt²/2J, dt/J]; b > 0: the damped closed form above."""
    smith = SmithPredictor.from_double_integrator(INERTIA, DT, 3)
    a, b = zoh_double_integrator(INERTIA, DT)
    np.testing.assert_allclose(smith.A, a, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(smith.B, b, rtol=1e-12)
    np.testing.assert_array_equal(smith.C, [[1.0, 0.0], [1.0, 0.0]])
    damping = np.array([0.5, 2.0])
    e = np.exp(-damping * DT / INERTIA)
    damped = SmithPredictor.from_double_integrator(INERTIA, DT, 3, damping=damping)
    np.testing.assert_allclose(damped.A[:, 0, 1], INERTIA / damping * (1.0 - e), rtol=1e-10)
    np.testing.assert_allclose(damped.A[:, 1, 1], e, rtol=1e-12)
    np.testing.assert_allclose(damped.B[:, 0], (DT - INERTIA / damping * (1.0 - e)) / damping, rtol=1e-9)
    np.testing.assert_allclose(damped.B[:, 1], (1.0 - e) / damping, rtol=1e-10)


# -- Smith predictor acceptance ---------------------------------------------------------------
@pytest.mark.parametrize("where", ["output", "input"])
@pytest.mark.parametrize("delay_steps", [20, 32])
def test_smith_loop_is_the_delay_free_loop_shifted(delay_steps, where):
    """y_meas,k = y_free,(k-d) for k ≥ d and 0 before, to 1e-12 rad; with the delay on the output
    the plant itself moves as without delay (y_true = y_free)."""
    y_free, _ = run_loop(DifferencePD(KP, KD), 0)
    predictor = SmithPredictor.from_double_integrator(INERTIA, DT, delay_steps)
    smith = DelayCompensatedController(DifferencePD(KP, KD), predictor)
    y_true, y_meas = run_loop(smith, delay_steps, where)
    np.testing.assert_allclose(y_meas[delay_steps:], y_free[:-delay_steps], rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(y_meas[:delay_steps], 0.0)
    if where == "output":
        np.testing.assert_allclose(y_true, y_free, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(y_free[-1], Q_REF, atol=1e-6)  # and it settles on the reference


def test_without_the_predictor_the_delayed_loop_overshoots_or_diverges():
    """Same gains: 20 ms of delay raises the overshoot from ~4 % to ~40 %; the seed's 32 ms makes
    the loop unstable (|q| > 100·|q_ref| within 1.5 s)."""
    free = overshoot(run_loop(DifferencePD(KP, KD), 0)[0])
    delayed_20 = overshoot(run_loop(DifferencePD(KP, KD), 20)[1])
    y_32 = run_loop(DifferencePD(KP, KD), 32)[1]
    print(f"overshoot delay-free {free}, 20 ms no predictor {delayed_20}, "
          f"32 ms peak |q|/|q_ref| {np.max(np.abs(y_32 / Q_REF), axis=0)}")
    assert np.all(free < 0.06)
    assert np.all(delayed_20 > 5.0 * free)
    assert np.all(np.max(np.abs(y_32 / Q_REF), axis=0) > 100.0)


def test_feedforward_is_left_out_of_the_model():
    """Plant J q̈ = τ - g with τ_ff = g = (3 N·m): the model sees τ - τ_ff, so the loop still equals
    the gravity-free delay-free loop shifted by d (a model fed τ would integrate g and drift)."""
    y_free, _ = run_loop(DifferencePD(KP, KD), 0)
    smith = DelayCompensatedController(DifferencePD(KP, KD), SmithPredictor.from_double_integrator(INERTIA, DT, 20))
    _, y_meas = run_loop(smith, 20, gravity=3.0, tau_ff=3.0)
    np.testing.assert_allclose(y_meas[20:], y_free[:-20], rtol=0.0, atol=1e-12)


def test_zero_delay_changes_nothing_and_error_sq_uses_the_measured_q():
    """d = 0: y_c = y + ŷ_k - ŷ_k = y. error_sq = Σ (q_ref - q_measured)², not the corrected q."""
    predictor = SmithPredictor.from_double_integrator(INERTIA, DT, 0)
    y = np.array([0.1, -0.2])
    for u in ([1.0, 2.0], [-3.0, 0.5]):
        np.testing.assert_array_equal(predictor.step(y, np.array(u)), y)
    smith = DelayCompensatedController(DifferencePD(KP, KD), SmithPredictor.from_double_integrator(INERTIA, DT, 5))
    ref, fb = JointReference.zeros(2), JointFeedback.zeros(2)
    ref.q[:] = Q_REF
    for q in ([0.0, 0.0], [0.01, -0.02], [0.03, -0.05]):
        fb.q[:] = q
        smith.step(ref, fb, np.zeros(2))
        assert smith.error_sq == pytest.approx(float(np.sum((Q_REF - fb.q) ** 2)), rel=1e-14)


def test_smith_controller_frequency_response():
    """e -> u: K/(1 + K·P(z)(1 - z^-d)), with K = kp + kd(1 - z⁻¹)/dt and P(z) = dt²(z + 1)/(2J(z - 1)²)."""
    d = 7
    omega = np.array([1.0, 30.0, 300.0])
    smith = DelayCompensatedController(DifferencePD(KP, KD), SmithPredictor.from_double_integrator(INERTIA, DT, d))
    z = np.exp(1j * omega * DT)[None, :]
    k = KP[:, None] + KD[:, None] * (1.0 - 1.0 / z) / DT
    plant = DT**2 * (z + 1.0) / (2.0 * INERTIA[:, None] * (z - 1.0) ** 2)
    np.testing.assert_allclose(smith.frequency_response(omega), k / (1.0 + k * plant * (1.0 - z ** (-d))), rtol=1e-9)


@pytest.mark.parametrize("kwargs", [{"D": 0.1}, {"delay_steps": -1}, {"delay_steps": 1.5}, {"A": np.eye(3)}])
def test_smith_predictor_rejects_bad_models(kwargs):
    args = {"A": np.eye(2), "B": [0.0, 1.0], "C": [1.0, 0.0], "delay_steps": 2, "dt": DT, "n": 2} | kwargs
    with pytest.raises(ValueError):
        SmithPredictor(**args)


def test_smith_controller_rejects_a_mismatched_predictor():
    with pytest.raises(ValueError):
        DelayCompensatedController(DifferencePD(KP, KD), SmithPredictor.from_double_integrator(np.ones(3), DT, 2))


# -- the seed's compensator z/(z - a) ------------------------------------------------------------
def test_phase_lead_response_matches_the_closed_form():
    """arg H = θ - atan2(sin θ, cos θ - a), |H| = (1 - a)/√(1 - 2a cos θ + a²) for a = (0.95, -0.5)."""
    a = np.array([0.95, -0.5])
    block = PhaseLead(a, 2)
    omega = 2.0 * math.pi * np.array([0.1, 1.0, 10.0, 100.0, 400.0])
    theta = omega * DT
    phase = np.degrees(theta[None, :] - np.arctan2(np.sin(theta)[None, :], np.cos(theta)[None, :] - a[:, None]))
    gain = (1.0 - a[:, None]) / np.sqrt(1.0 - 2.0 * a[:, None] * np.cos(theta)[None, :] + a[:, None] ** 2)
    np.testing.assert_allclose(block.phase_deg_at(omega, DT), phase, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.abs(block.frequency_response(omega, DT)), gain, rtol=1e-12)
    assert np.all(phase[0] < 0.0) and np.all(phase[1] > 0.0)  # a > 0: lag everywhere; a < 0: lead


def test_seed_compensator_is_a_49_degree_lag_at_10_hz():
    """a = 0.95, dt = 1 ms, 10 Hz: θ = 0.02π, phase = θ - atan2(sin θ, cos θ - 0.95) = -48.99°,
    |H| = 0.632. The time-domain steady state of a 10 Hz sine through step() shows the same."""
    block = PhaseLead(0.95, 1)
    phase_deg = float(block.phase_deg_at(2.0 * math.pi * 10.0, DT)[0, 0])
    print(f"seed z/(z - 0.95) at 1 kHz, 10 Hz: phase {phase_deg:.2f} deg (a lag)")
    assert phase_deg == pytest.approx(-48.9886, abs=1e-3)
    t = np.arange(3000) * DT
    y = np.array([block.step(np.array([math.sin(2.0 * math.pi * 10.0 * tk)]))[0] for tk in t])
    tail = slice(1000, None)  # transient a^1000 ≈ 5e-23 gone
    basis = np.stack([np.sin(2.0 * math.pi * 10.0 * t[tail]), np.cos(2.0 * math.pi * 10.0 * t[tail])], axis=1)
    (in_phase, quadrature), *_ = np.linalg.lstsq(basis, y[tail], rcond=None)
    assert math.degrees(math.atan2(quadrature, in_phase)) == pytest.approx(phase_deg, abs=1e-9)
    assert math.hypot(in_phase, quadrature) == pytest.approx(0.6324952, abs=1e-6)


def test_phase_lead_has_unit_dc_gain_and_is_the_first_order_lag():
    """Unit step: y_k = 1 - a^k (→ 1); for 0 < a < 1 identical to FirstOrderLag with τ = -dt/ln a."""
    a = 0.95
    block = PhaseLead(a, 1)
    lag = FirstOrderLag(DT, 1, time_constant_s=-DT / math.log(a))
    for k in range(1, 400):
        np.testing.assert_allclose(block.step(np.ones(1)), 1.0 - a**k, rtol=1e-12)
        np.testing.assert_allclose(lag.step(np.ones(1)), block.y, rtol=1e-12)
    np.testing.assert_allclose(np.abs(block.frequency_response(0.0, DT)), 1.0, rtol=1e-15)
    with pytest.raises(ValueError):
        PhaseLead(1.0, 1)


# -- constant-velocity extrapolation -------------------------------------------------------------
def test_constant_velocity_predictor():
    """q_pred = q + qd·delay. On q(t) = q0 + v t the prediction from t - δ is q(t) exactly; on
    q = A sin(ω t) the error is at most ½·A ω²·δ² (Taylor remainder)."""
    delay_s = np.array([0.032, 0.01])
    predictor = ConstantVelocityPredictor(delay_s, 2)
    q0, v = np.array([0.2, -1.0]), np.array([1.5, -3.0])
    t = 0.7
    np.testing.assert_allclose(predictor.predict(q0 + v * (t - delay_s), v), q0 + v * t, rtol=1e-14)
    amplitude, omega = 0.3, 2.0 * math.pi * 2.0
    for t in np.linspace(0.0, 1.0, 101):
        past = t - delay_s
        pred = predictor.predict(amplitude * np.sin(omega * past), amplitude * omega * np.cos(omega * past))
        assert np.all(np.abs(pred - amplitude * np.sin(omega * t)) <= 0.5 * amplitude * omega**2 * delay_s**2)


# -- the lead for a delay and the compensated feedback ------------------------------------------------
def test_lead_for_a_delay_is_the_tustin_lead():
    """for_delay(T, α): H(e^(jω dt)) = (1 + j ω_a T')/(1 + j ω_a αT'), T' = T/(1 − α), at the
    Tustin-warped ω_a = (2/dt)·tan(ω dt/2), to 1e-12; so DC gain 1, gain 1/α at the Nyquist
    frequency, and a low-frequency phase slope d arg H/dω = T' − αT' = T (the time advance)."""
    advance_s, alpha = 7e-3, 0.2
    block = PhaseLead.for_delay(advance_s, alpha, DT, 1)
    lead_s = advance_s / (1.0 - alpha)
    omega = 2.0 * math.pi * np.array([0.01, 1.0, 10.0, 40.0, 200.0])
    warped = 2.0 / DT * np.tan(omega * DT / 2.0)
    expected = (1.0 + 1j * warped * lead_s) / (1.0 + 1j * warped * alpha * lead_s)
    np.testing.assert_allclose(block.frequency_response(omega, DT)[0], expected, rtol=1e-12)
    assert abs(block.frequency_response(0.0, DT)[0, 0]) == pytest.approx(1.0, rel=1e-12)
    assert abs(block.frequency_response(math.pi / DT, DT)[0, 0]) == pytest.approx(1.0 / alpha, rel=1e-9)
    slope_s = math.radians(float(block.phase_deg_at(omega[0], DT)[0, 0])) / omega[0]
    assert slope_s == pytest.approx(advance_s, rel=1e-6)
    np.testing.assert_array_equal(PhaseLead.for_delay(0.0, alpha, DT, 1).frequency_response(omega, DT), 1.0)


def test_lead_recursion_is_its_transfer_function():
    """A 10 Hz sine through step() (from rest at its first sample after reset(None)) settles on
    |H|·sin(ωt + arg H) of frequency_response, the zero included."""
    block = PhaseLead.for_delay(5e-3, 0.3, DT, 1)
    block.reset(None)
    omega = 2.0 * math.pi * 10.0
    t = np.arange(2000) * DT
    y = np.array([block.step(np.array([math.sin(omega * tk)]))[0] for tk in t])
    response = block.frequency_response(omega, DT)[0, 0]
    tail = slice(500, None)
    np.testing.assert_allclose(y[tail], abs(response) * np.sin(omega * t[tail] + np.angle(response)), atol=1e-10)


class RecordingController(JointController):
    """Returns zero torque and keeps the q and qd it was given."""

    def __init__(self, n):
        super().__init__(np.full(n, 10.0), DT)
        self.seen_q, self.seen_qd = [], []

    def reset(self):
        pass

    def step(self, ref, fb, tau_ff):
        self.seen_q.append(fb.q.copy())
        self.seen_qd.append(fb.qd.copy())
        return self.torque


@pytest.mark.parametrize("compensator", [
    ConstantVelocityPredictor(0.006, 2), PhaseLead.for_delay(0.006, 0.2, DT, 2),
    SmithPredictor.from_double_integrator(INERTIA, DT, 6, stiffness=1.0, damping=0.1),
], ids=["predict", "lead", "smith"])
def test_the_controller_sees_the_rate_of_the_compensated_position(compensator):
    """fb.qd the backward difference of fb.q: the inner controller gets q_c and exactly the backward
    difference of q_c (after the first tick), so its linear model K acts on q_c as a whole."""
    inner = RecordingController(2)
    wrapped = DelayCompensatedController(inner, compensator)
    wrapped.reset()
    ref, fb = JointReference.zeros(2), JointFeedback.zeros(2)
    q_prev = np.zeros(2)
    for k in range(200):
        q = np.array([0.3 * math.sin(0.05 * k), -0.2 + 0.001 * k])
        fb.q[:], fb.qd[:] = q, (q - q_prev) / DT
        q_prev = q
        wrapped.torque[:] = 0.0
        wrapped.step(ref, fb, np.array([0.5, -0.5]))  # u_model = τ − τ_ff drives the Smith model
    seen_q, seen_qd = np.array(inner.seen_q), np.array(inner.seen_qd)
    np.testing.assert_allclose(seen_qd[1:], np.diff(seen_q, axis=0) / DT, rtol=1e-9, atol=1e-9)
    assert not np.allclose(seen_q[5:], np.array([[0.3 * math.sin(0.05 * k), -0.2 + 0.001 * k]
                                                  for k in range(5, 200)]))  # it did compensate


def test_compensated_frequency_response():
    """-y -> u: K·F_y/(1 + K·F_u): predict F_y = 1 + T(1 − z⁻¹)/dt, lead F_y = H(z), F_u = 0."""
    omega = np.array([1.0, 60.0, 900.0])
    z_inv = np.exp(-1j * omega * DT)[None, :]
    k = KP[:, None] + KD[:, None] * (1.0 - z_inv) / DT
    predict = DelayCompensatedController(DifferencePD(KP, KD), ConstantVelocityPredictor(0.004, 2))
    np.testing.assert_allclose(predict.frequency_response(omega), k * (1.0 + 0.004 * (1.0 - z_inv) / DT), rtol=1e-12)
    lead = PhaseLead.for_delay(0.004, 0.25, DT, 2)
    wrapped = DelayCompensatedController(DifferencePD(KP, KD), lead)
    np.testing.assert_allclose(wrapped.frequency_response(omega), k * lead.frequency_response(omega, DT), rtol=1e-12)


def test_a_virtual_spring_keeps_a_held_load_out_of_the_smith_prediction():
    """Constant feedback torque u from rest (a load the ground carries in stance): the free model
    (k = 0) predicts ŷ_k − ŷ_(k−d) = u·dt²·(2kd − d²)/(2J), growing without bound; held by a
    critically damped spring (k = J ω², b = 2Jω) the correction P̂(z)(1 − z^−d)·u tends to 0."""
    d, u = 7, np.array([0.5, 0.5])
    free = SmithPredictor.from_double_integrator(INERTIA, DT, d)
    omega = 2.0 * math.pi * 3.0
    held = SmithPredictor.from_double_integrator(INERTIA, DT, d, damping=2 * omega * INERTIA, stiffness=omega**2 * INERTIA)
    steps = 3000
    for _ in range(steps):
        free_c, held_c = free.step(np.zeros(2), u).copy(), held.step(np.zeros(2), u).copy()
    k = steps  # each step advances the model by the input first: ŷ after k inputs, u·dt²·k²/(2J)
    np.testing.assert_allclose(free_c, u * DT**2 * (2 * k * d - d**2) / (2 * INERTIA), rtol=1e-9)
    assert np.all(np.abs(held_c) < 1e-9) and np.all(np.abs(free_c) > 0.05)  # 0.21, 0.052 rad after 3 s
