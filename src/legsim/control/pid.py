"""Joint PID vectorised over joints, with output saturation, anti-windup and a filtered
derivative on the measurement.

    e = q_ref - q
    D = kd·(qd_ref - ẏ),   ẏ: backward difference of the measured q through a first-order
                            low-pass, ẏ_k = a·ẏ_(k-1) + (1 - a)·(q_k - q_(k-1))/dt, a = exp(-2π f_c dt)
    u = kp·e + I + D + τ_ff,  τ = clip(u, ±τ_max)

Integrator I (bounded to ±integral_limit), anti-windup:
- clamping: I integrates ki·e·dt only when that does not push a saturated output further out;
- back-calculation: İ = ki·e + k_b·(τ - u), which bleeds the integrator while saturated.
Using the measured position for the derivative avoids a kick when q_ref jumps, and qd_ref
(from the planner) keeps the damping from fighting a moving reference.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class PidGains:
    """kp [N·m/rad], ki [N·m/(rad·s)], kd [N·m·s/rad]: (n,); derivative_cutoff_hz [Hz];
    integral_limit [N·m]; torque_limit [N·m]; anti_windup 'clamping' | 'back_calculation';
    back_calculation_gain k_b [1/s]."""

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray
    derivative_cutoff_hz: float
    integral_limit: float
    torque_limit: float
    anti_windup: str = "clamping"
    back_calculation_gain: float = 10.0


class JointPid:
    """State: integrator (n,) [N·m], filtered rate (n,) [rad/s], last measurement (n,) [rad]."""

    uses_mass_matrix = False  # the loop computes M(q) only for controllers that read it

    def __init__(self, gains: PidGains, dt: float):
        self.gains, self.dt = gains, dt
        n = len(gains.kp)
        self._gain_rows = np.stack([gains.kp, gains.ki, gains.kd]).astype(float)
        self._constants = np.array(
            [
                dt,
                np.exp(-2.0 * np.pi * gains.derivative_cutoff_hz * dt),
                gains.integral_limit,
                gains.torque_limit,
                1.0 if gains.anti_windup == "back_calculation" else 0.0,
                gains.back_calculation_gain,
            ]
        )
        self.integral = np.zeros(n)
        self.rate = np.zeros(n)
        self.last_q = np.zeros(n)
        self.started = np.zeros(1, dtype=np.bool_)
        self.error_sq = 0.0  # Σ (q_ref - q)² of the last step [rad²]
        self.torque = np.zeros(n)  # output of the last step [N·m], overwritten by the next

    def reset(self) -> None:
        self.integral[:] = 0.0
        self.rate[:] = 0.0
        self.started[0] = False

    def step(self, q_ref, qd_ref, q, tau_ff) -> np.ndarray:
        """q_ref, qd_ref, q, tau_ff: (n,) [rad], [rad/s], [rad], [N·m] -> saturated torque (n,) [N·m]
        (the controller's ``torque`` array, overwritten by the next step: copy it to keep it)."""
        self.error_sq = _pid_step(
            q_ref, qd_ref, q, tau_ff, self._gain_rows, self._constants,
            self.integral, self.rate, self.last_q, self.started, self.torque,
        )
        return self.torque


@njit(cache=True)
def _pid_step(q_ref, qd_ref, q, tau_ff, gains, constants, integral, rate, last_q, started, torque):
    dt, alpha, integral_limit, torque_limit, back_calc, k_b = constants
    error_sq = 0.0
    for j in range(q.shape[0]):
        if started[0]:
            rate[j] = alpha * rate[j] + (1.0 - alpha) * (q[j] - last_q[j]) / dt
        last_q[j] = q[j]
        error = q_ref[j] - q[j]
        error_sq += error * error
        unsat = gains[0, j] * error + integral[j] + gains[2, j] * (qd_ref[j] - rate[j]) + tau_ff[j]
        torque[j] = min(max(unsat, -torque_limit), torque_limit)
        if back_calc:
            integral[j] += (gains[1, j] * error + k_b * (torque[j] - unsat)) * dt
        elif not (torque[j] != unsat and error * unsat > 0.0):
            integral[j] += gains[1, j] * error * dt
        integral[j] = min(max(integral[j], -integral_limit), integral_limit)
    started[0] = True
    return error_sq
