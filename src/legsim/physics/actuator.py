"""DC motor with its driver, per joint and vectorised (seed 000 §3.1.3, §3.2.4).

Driver: the torque command becomes a current command (limited to ±I_max), and the voltage that
drives that current against the back-EMF: V = R·i_cmd + Ke·N·ω, clipped to ±V_supply.
Motor: L di/dt = V - R i - Ke·N·ω, integrated exactly over the step with V and ω held (zero-order
hold), so the electrical time constant L/R may be shorter than the step. The joint torque is
τ = Kt·N·ī with ī the mean current over the step (no gear losses). N is the gear ratio, ω the
joint speed.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MotorParams:
    """R [Ω], L [H], Kt [N·m/A], Ke [V·s/rad] (motor side), supply [V], current limit [A], gear N."""

    resistance: float
    inductance: float
    kt: float
    ke: float
    supply_voltage: float
    current_limit: float
    gear_ratio: float

    @property
    def stall_torque(self) -> float:
        """Joint torque at full voltage and zero speed, ignoring the current limit [N·m]."""
        return self.kt * self.supply_voltage / self.resistance * self.gear_ratio

    @property
    def no_load_speed(self) -> float:
        """Joint speed at full voltage and zero torque [rad/s]."""
        return self.supply_voltage / (self.ke * self.gear_ratio)

    @property
    def peak_torque(self) -> float:
        """Joint torque at the current limit [N·m]."""
        return self.kt * self.gear_ratio * self.current_limit


@dataclass
class MotorOutput:
    """One step of the motor bank: joint torque [N·m], applied voltage [V], mean current [A],
    whether the driver clipped the voltage, electrical power drawn [W]; all (n,)."""

    torque: np.ndarray
    voltage: np.ndarray
    current: np.ndarray
    voltage_saturated: np.ndarray
    power: np.ndarray


class MotorBank:
    """n identical DC motors and drivers; holds the armature currents (n,) [A]."""

    def __init__(self, params: MotorParams, n: int, dt: float):
        self.params = params
        self.dt = dt
        self.current = np.zeros(n)
        tau_e = params.inductance / params.resistance
        self._decay = np.exp(-dt / tau_e)  # current decay over one step
        self._mean_weight = tau_e / dt * (1.0 - self._decay)  # mean of the decaying part

    def reset(self) -> None:
        self.current[:] = 0.0

    def driver_voltage(self, torque_cmd: np.ndarray, joint_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """torque_cmd, joint_speed: (n,) [N·m], [rad/s] -> voltage (n,) [V], saturated (n,) bool."""
        p = self.params
        current_cmd = np.clip(torque_cmd / (p.kt * p.gear_ratio), -p.current_limit, p.current_limit)
        voltage = p.resistance * current_cmd + p.ke * p.gear_ratio * joint_speed
        saturated = np.abs(voltage) > p.supply_voltage
        return np.clip(voltage, -p.supply_voltage, p.supply_voltage), saturated

    def apply_voltage(self, voltage: np.ndarray, joint_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance the currents one step; voltage, joint_speed: (n,) -> (torque [N·m], mean current [A])."""
        p = self.params
        steady = (voltage - p.ke * p.gear_ratio * joint_speed) / p.resistance
        start = self.current
        mean = steady + (start - steady) * self._mean_weight
        self.current = steady + (start - steady) * self._decay
        return p.kt * p.gear_ratio * mean, mean

    def step(self, torque_cmd: np.ndarray, joint_speed: np.ndarray) -> MotorOutput:
        """Driver and motor for one step: torque command (n,) [N·m] at joint speed (n,) [rad/s]."""
        voltage, saturated = self.driver_voltage(torque_cmd, joint_speed)
        torque, current = self.apply_voltage(voltage, joint_speed)
        return MotorOutput(torque, voltage, current, saturated, voltage * current)
