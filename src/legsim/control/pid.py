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

    def __init__(self, gains: PidGains, dt: float):
        self.gains, self.dt = gains, dt
        self.alpha = float(np.exp(-2.0 * np.pi * gains.derivative_cutoff_hz * dt))
        n = len(gains.kp)
        self.integral = np.zeros(n)
        self.rate = np.zeros(n)
        self.last_q: np.ndarray | None = None

    def reset(self) -> None:
        self.integral[:] = 0.0
        self.rate[:] = 0.0
        self.last_q = None

    def step(self, q_ref, qd_ref, q, tau_ff) -> np.ndarray:
        """q_ref, qd_ref, q, tau_ff: (n,) [rad], [rad/s], [rad], [N·m] -> saturated torque (n,) [N·m]."""
        g, dt = self.gains, self.dt
        if self.last_q is not None:
            raw = (q - self.last_q) / dt
            self.rate = self.alpha * self.rate + (1.0 - self.alpha) * raw
        self.last_q = q.copy()
        error = q_ref - q
        unsat = g.kp * error + self.integral + g.kd * (qd_ref - self.rate) + tau_ff
        torque = np.clip(unsat, -g.torque_limit, g.torque_limit)
        self._integrate(error, unsat, torque)
        return torque

    def _integrate(self, error, unsat, torque) -> None:
        g, dt = self.gains, self.dt
        if g.anti_windup == "back_calculation":
            self.integral += (g.ki * error + g.back_calculation_gain * (torque - unsat)) * dt
        else:
            pushing_out = (unsat != torque) & (np.sign(error) == np.sign(unsat))
            self.integral += np.where(pushing_out, 0.0, g.ki * error * dt)
        np.clip(self.integral, -g.integral_limit, g.integral_limit, out=self.integral)
