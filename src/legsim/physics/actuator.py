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
from numba import njit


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
        decay = np.exp(-dt / tau_e)  # current decay over one step
        self._constants = np.array(
            [
                params.resistance,
                params.kt * params.gear_ratio,
                params.ke * params.gear_ratio,
                params.supply_voltage,
                params.current_limit,
                decay,
                tau_e / dt * (1.0 - decay),  # mean of the decaying part over the step
            ]
        )
        self.output = MotorOutput(*(np.zeros(n) for _ in range(3)), np.zeros(n, dtype=np.bool_), np.zeros(n))

    def reset(self) -> None:
        self.current[:] = 0.0

    def apply_voltage(self, voltage: np.ndarray, joint_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance the currents one step; voltage, joint_speed: (n,) -> (torque [N·m], mean current [A])."""
        torque, mean = np.zeros(len(voltage)), np.zeros(len(voltage))
        _motor(np.asarray(voltage, float), np.asarray(joint_speed, float), self._constants, self.current, torque, mean)
        return torque, mean

    def drive(self, torque_cmd, qvel, dof_idx, ctrl, actuator_ids, passive, bias, smooth) -> tuple[float, int]:
        """One step for joints at ``dof_idx`` of MuJoCo's qvel (nv,): writes actuator torques into
        ``ctrl`` and smooth = passive - bias + actuation (the generalized force without contact,
        (nv,)). Returns the electrical energy drawn over the step [J] (regeneration not credited)
        and the number of motors whose voltage saturated. Outputs are in ``self.output``."""
        out = self.output
        energy, saturated = _drive(
            torque_cmd, qvel, dof_idx, self._constants, self.current, out.torque, out.voltage, out.current,
            out.voltage_saturated, out.power, ctrl, actuator_ids, passive, bias, smooth, self.dt,
        )
        return energy, int(saturated)

    def step(self, torque_cmd: np.ndarray, joint_speed: np.ndarray) -> MotorOutput:
        """Driver and motor for one step: torque command (n,) [N·m] at joint speed (n,) [rad/s].
        The returned MotorOutput is reused (overwritten) by the next call."""
        out = self.output
        _driver(torque_cmd, joint_speed, self._constants, out.voltage, out.voltage_saturated)
        _motor(out.voltage, joint_speed, self._constants, self.current, out.torque, out.current)
        np.multiply(out.voltage, out.current, out=out.power)
        return out


@njit(cache=True)
def _drive(
    torque_cmd, qvel, dof_idx, constants, current, out_torque, out_voltage, out_current, saturated, out_power,
    ctrl, actuator_ids, passive, bias, smooth, dt,
):
    """Driver + motor for the joints at ``dof_idx``; writes the outputs, ctrl (actuator torques)
    and smooth = passive - bias + actuation (nv,). Returns (energy drawn [J], saturated count)."""
    smooth[:] = passive - bias
    speed = np.empty(torque_cmd.shape[0])
    for j in range(speed.shape[0]):
        speed[j] = qvel[dof_idx[j]]
    _driver(torque_cmd, speed, constants, out_voltage, saturated)
    _motor(out_voltage, speed, constants, current, out_torque, out_current)
    energy = 0.0
    for j in range(speed.shape[0]):
        ctrl[actuator_ids[j]] = out_torque[j]
        smooth[dof_idx[j]] += out_torque[j]
        out_power[j] = out_voltage[j] * out_current[j]
        energy += max(out_power[j], 0.0) * dt
    return energy, np.count_nonzero(saturated)


@njit(cache=True)
def _driver(torque_cmd, joint_speed, constants, voltage, saturated):
    """V = R·clip(τ/(Kt N), ±I_max) + Ke N ω, clipped to ±V_supply; writes voltage, saturated."""
    resistance, torque_per_amp, emf_per_rad, supply, current_limit = constants[0:5]
    for j in range(torque_cmd.shape[0]):
        current_cmd = min(max(torque_cmd[j] / torque_per_amp, -current_limit), current_limit)
        v = resistance * current_cmd + emf_per_rad * joint_speed[j]
        saturated[j] = abs(v) > supply
        voltage[j] = min(max(v, -supply), supply)


@njit(cache=True)
def _motor(voltage, joint_speed, constants, current, torque, mean_current):
    """Exact zero-order-hold step of L di/dt = V - R i - Ke N ω; writes current (end of step),
    mean_current over the step and torque = Kt N ī."""
    resistance, torque_per_amp, emf_per_rad = constants[0:3]
    decay, mean_weight = constants[5], constants[6]
    for j in range(voltage.shape[0]):
        steady = (voltage[j] - emf_per_rad * joint_speed[j]) / resistance
        mean_current[j] = steady + (current[j] - steady) * mean_weight
        current[j] = steady + (current[j] - steady) * decay
        torque[j] = torque_per_amp * mean_current[j]
