"""DC motor with its driver and drive train, per joint and vectorised (seed 000 §3.1.3, §3.2.4).

Driver: the torque command becomes a current command limited to ±I_max; an optional first-order
current-loop lag (time constant τ_d, seed 000 §2.3) filters it, stepped exactly, the step's mean
being what the driver applies; the voltage that drives that current against the back-EMF is
V = R0·i_d + Ke·N·ω, clipped to ±duty·V_supply (PWM duty limit; the driver uses the nominal R0).
Motor: L di/dt = V − R i − Ke·N·ω, integrated exactly over the step with V and ω held (zero-order
hold), so the electrical time constant L/R may be shorter than the step; R = R(T) of the winding
temperature when the thermal model is on (motor_thermal.py), else R0. The motor torque is
τ_m = s·Kt·N·y with y = ī, the mean current over the step, or its torque-making current through
the Prandtl–Ishlinskii operator when hysteresis is on (hysteresis.py: a sum of plays, pinched at
zero current), and s a per-joint torque factor (1; lower it for a weakened motor). Without
backlash the joint gets τ_m and ω is the joint speed; with backlash (backlash.py) ω is the rotor's
speed, the joint gets τ_m only while the gear is engaged (plus the impulse of an engagement) and a
free rotor is integrated here; ``prepare`` decides the gear's mode before each mj_step1. N is the
gear ratio; no gear losses.
"""

from dataclasses import dataclass
from math import exp
from typing import Callable, NamedTuple

import numpy as np
from numba import njit

from legsim.core.kernel_args import bind
from legsim.physics.actuation.backlash import BacklashParams, engage_or_separate
from legsim.physics.actuation.hysteresis import NO_HYSTERESIS, HysteresisParams, PlayTable, torque_current
from legsim.physics.actuation.thermal import ThermalParams, thermal_step, winding_resistance

# entries of the parameter array the kernels get
R0, TORQUE_PER_AMP, EMF_PER_RAD, V_MAX, I_MAX, INDUCTANCE, DT = range(7)
LAG_ON, LAG_DECAY, LAG_MEAN = range(7, 10)
THERMAL_ON, C_TH, R_TH, T_AMBIENT, T_REFERENCE, ALPHA, T_WARN = range(10, 17)
BACKLASH_ON, HALF_BAND, ROTOR_J = range(17, 20)
DECAY, MEAN_WEIGHT = 20, 21  # e^(−dt R0/L) and (L/R0)/dt·(1 − e^(−dt R0/L)): the current step at R0
N_PARAMS = 22
# rows of the state array (rows, n)
CURRENT, LAGGED, TEMPERATURE, ROTOR_ANGLE, ROTOR_SPEED, TORQUE_SCALE = range(6)
GEAR_SIDE, IMPULSE, APPLIED_PREV, LINK_SPEED_PREV = range(6, 10)  # backlash: mode 0/±1, [N·m], [N·m], [rad/s]
N_STATE = 10
# rows of the float output array and of the flag array
OUT_TORQUE, OUT_VOLTAGE, OUT_CURRENT, OUT_POWER, OUT_MOTOR_TORQUE, OUT_CURRENT_CMD = range(6)
FLAG_SATURATED, FLAG_OVERHEATED = range(2)


class MotorArrays(NamedTuple):
    """A MotorBank's arrays as its kernels take them: p (N_PARAMS,) parameters (entries named by
    the module constants), state (N_STATE, n) and out (6, n) (rows named by the constants), flags
    (2, n) bool, onsets (n,) overheat onsets, hyst the PlayTable, plays (n, K) its play states [A]."""

    p: np.ndarray
    state: np.ndarray
    out: np.ndarray
    flags: np.ndarray
    onsets: np.ndarray
    hyst: PlayTable
    plays: np.ndarray


class JointBuffers(NamedTuple):
    """MuJoCo's buffers at the motors' n joints, for ``drive`` and ``prepare``: torque_cmd (n,) the
    command of this step [N·m] (the plant's own copy); qpos (nq,), qvel (nv,), qpos_idx, dof_idx,
    actuator_ids (n,) the joints' addresses; ctrl (nu,) written with the joint torques; armature
    (nv,) model.dof_armature (backlash: J_m when engaged); passive, bias (nv,) qfrc_passive and
    qfrc_bias; smooth (nv,) written with passive − bias + actuation [N, N·m]."""

    torque_cmd: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    qpos_idx: np.ndarray
    dof_idx: np.ndarray
    actuator_ids: np.ndarray
    ctrl: np.ndarray
    armature: np.ndarray
    passive: np.ndarray
    bias: np.ndarray
    smooth: np.ndarray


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


@dataclass(frozen=True)
class ActuatorExtras:
    """The drive train's non-idealities; the defaults are the ideal driver and motor. current_lag_s
    τ_d [s] (0: none), max_duty (|V| ≤ max_duty·V_supply), hysteresis, thermal and backlash
    models (None: off)."""

    current_lag_s: float = 0.0
    max_duty: float = 1.0
    hysteresis: HysteresisParams | None = None
    thermal: ThermalParams | None = None
    backlash: BacklashParams | None = None


@dataclass
class MotorOutput:
    """One step of the motor bank, all (n,): joint torque [N·m] (the motor's torque on the link:
    with backlash, zero while the gear is free, and without an engagement's impulse), applied
    voltage [V], mean current [A], whether the driver clipped the voltage, electrical power drawn
    [W], motor (electromagnetic) torque at the rotor [N·m], the driver's current command over the
    step (after limit and lag) [A], winding temperature [°C] (NaN without the thermal model) and
    whether it is above the rated temperature."""

    torque: np.ndarray
    voltage: np.ndarray
    current: np.ndarray
    voltage_saturated: np.ndarray
    power: np.ndarray
    motor_torque: np.ndarray
    current_cmd: np.ndarray
    temperature_degc: np.ndarray
    overheated: np.ndarray


class MotorBank:
    """n identical DC motors, drivers and drive trains. State (n,) each: armature ``current`` [A],
    ``lagged_current`` (the driver's lagged current command at the end of the step) [A],
    ``temperature_degc``, ``rotor_angle`` [rad] and ``rotor_speed`` [rad/s] (joint units; backlash
    only), ``gear_side`` (backlash: 0 free, ±1 engaged), ``torque_scale`` [-] (1 nominal),
    ``overheat_onsets`` (times each motor crossed the rated temperature upwards), ``plays_a``
    (n, K) the hysteresis operator's play states [A]."""

    def __init__(self, params: MotorParams, n: int, dt: float, extras: ActuatorExtras = ActuatorExtras()):
        self.params, self.extras, self.dt = params, extras, dt
        self._params = _parameter_array(params, extras, dt)
        self._hysteresis = NO_HYSTERESIS if extras.hysteresis is None else extras.hysteresis.table()
        self.plays_a = np.zeros((n, self._hysteresis.radii_a.shape[0]))
        self._state = np.zeros((N_STATE, n))
        self._out = np.zeros((6, n))
        self._flags = np.zeros((2, n), dtype=np.bool_)
        self.overheat_onsets = np.zeros(n, dtype=np.int64)
        s, o, f = self._state, self._out, self._flags
        self.current, self.lagged_current = s[CURRENT], s[LAGGED]
        self.temperature_degc, self.torque_scale = s[TEMPERATURE], s[TORQUE_SCALE]
        self.rotor_angle, self.rotor_speed, self.gear_side = s[ROTOR_ANGLE], s[ROTOR_SPEED], s[GEAR_SIDE]
        self.output = MotorOutput(
            o[OUT_TORQUE], o[OUT_VOLTAGE], o[OUT_CURRENT], f[FLAG_SATURATED], o[OUT_POWER], o[OUT_MOTOR_TORQUE],
            o[OUT_CURRENT_CMD], s[TEMPERATURE], f[FLAG_OVERHEATED],
        )
        self.arrays = MotorArrays(self._params, s, o, f, self.overheat_onsets, self._hysteresis, self.plays_a)
        self.reset()

    def reset(self, link_angle: np.ndarray | None = None, link_speed: np.ndarray | None = None) -> None:
        """Currents, lag and hysteresis to zero, windings to their initial temperature, torque
        factors to 1; gears free with the rotors at the link angle (n,) [rad] and speed (n,) [rad/s]
        (zero if not given)."""
        s = self._state
        s[:] = 0.0
        self.plays_a[:] = 0.0
        s[TORQUE_SCALE] = 1.0
        thermal = self.extras.thermal
        s[TEMPERATURE] = thermal.ambient_degc + thermal.initial_rise_k if thermal is not None else np.nan
        if link_angle is not None:
            s[ROTOR_ANGLE] = link_angle
        if link_speed is not None:
            s[ROTOR_SPEED] = link_speed
            s[LINK_SPEED_PREV] = link_speed
        self._flags[:] = False
        self.overheat_onsets[:] = 0

    def heat_windings(self, joints: np.ndarray, kelvin: float) -> None:
        """Add ``kelvin`` [K] (negative: remove) to the winding temperature of the motors selected
        by ``joints`` ((n,) bool or indices); they then cool with the thermal time constant."""
        if self.extras.thermal is None:
            raise ValueError("heating the windings needs the thermal model (actuator.thermal.enabled = true)")
        self.temperature_degc[joints] += kelvin

    def apply_voltage(self, voltage: np.ndarray, joint_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance the motors one step with the driver bypassed; voltage, joint_speed: (n,) ->
        (motor torque [N·m], mean current [A]), views into ``output``."""
        _apply_voltage(np.asarray(voltage, float), np.asarray(joint_speed, float), self.arrays)
        return self.output.motor_torque, self.output.current

    def step(self, torque_cmd: np.ndarray, joint_speed: np.ndarray) -> MotorOutput:
        """Driver and motor for one step: torque command (n,) [N·m] at joint (rotor) speed (n,)
        [rad/s]; no transmission, so ``torque`` = ``motor_torque``. The returned MotorOutput is
        reused (overwritten) by the next call."""
        _bank_step(np.asarray(torque_cmd, float), np.asarray(joint_speed, float), self.arrays)
        return self.output

    def prepare(self, joints: JointBuffers) -> None:
        """Backlash only (else nothing): before mj_step1, decide each gear's mode for the coming
        step from the joints' qpos and qvel, and set their armature: J_m when engaged, 0 when free."""
        if self.extras.backlash is not None:
            _prepare(self.arrays, joints)

    def drive(self, joints: JointBuffers) -> tuple[float, int]:
        """One step on joints.torque_cmd at the joints' qvel: writes the joint torques into
        joints.ctrl and joints.smooth = passive - bias + actuation (the generalized force without
        contact). Returns the electrical energy drawn over the step [J] (regeneration not credited)
        and the number of motors whose voltage saturated. Outputs are in ``self.output``."""
        energy, saturated = _drive(self.arrays, joints)
        return energy, int(saturated)

    def bound_drive(self, joints: JointBuffers) -> Callable[[], tuple[float, int]]:
        """``drive(joints)`` compiled once for these buffers (core.kernel_args.bind), for the plant's
        every step: returns (energy [J], saturated count as a numpy integer)."""
        return bind(_drive, self.arrays, joints)

    def bound_prepare(self, joints: JointBuffers) -> Callable[[], None]:
        """``prepare(joints)`` compiled once for these buffers; only for a bank with backlash."""
        return bind(_prepare, self.arrays, joints)


def _parameter_array(params: MotorParams, extras: ActuatorExtras, dt: float) -> np.ndarray:
    """The kernels' parameters (entries named by the module constants)."""
    p = np.zeros(N_PARAMS)
    p[R0], p[INDUCTANCE], p[DT], p[I_MAX] = params.resistance, params.inductance, dt, params.current_limit
    p[TORQUE_PER_AMP], p[EMF_PER_RAD] = params.kt * params.gear_ratio, params.ke * params.gear_ratio
    p[V_MAX] = extras.max_duty * params.supply_voltage
    tau_e = params.inductance / params.resistance
    p[DECAY] = np.exp(-dt / tau_e)
    p[MEAN_WEIGHT] = tau_e / dt * (1.0 - p[DECAY])
    if extras.current_lag_s > 0:
        decay = np.exp(-dt / extras.current_lag_s)
        p[LAG_ON], p[LAG_DECAY], p[LAG_MEAN] = 1.0, decay, extras.current_lag_s / dt * (1.0 - decay)
    thermal = extras.thermal
    if thermal is not None:
        p[THERMAL_ON], p[C_TH], p[R_TH] = 1.0, thermal.thermal_capacitance, thermal.thermal_resistance
        p[T_AMBIENT], p[T_REFERENCE] = thermal.ambient_degc, thermal.reference_degc
        p[ALPHA], p[T_WARN] = thermal.alpha_per_k, thermal.warn_degc
    gear = extras.backlash
    if gear is not None:
        p[BACKLASH_ON], p[HALF_BAND], p[ROTOR_J] = 1.0, gear.width_rad / 2, gear.rotor_inertia
    return p


@njit(cache=True)
def _drive(bank, joints):
    """Driver, motor and gear (MotorArrays bank) for the joints (JointBuffers) at joints.dof_idx;
    writes the outputs, joints.ctrl (joint torques) and joints.smooth = passive - bias + actuation
    (nv,). Returns (energy drawn [J], saturated count)."""
    p, state, out, flags = bank.p, bank.state, bank.out, bank.flags
    torque_cmd, qvel, dof_idx, ctrl, actuator_ids, smooth = (
        joints.torque_cmd, joints.qvel, joints.dof_idx, joints.ctrl, joints.actuator_ids, joints.smooth,
    )
    smooth[:] = joints.passive - joints.bias
    backlash = p[BACKLASH_ON] > 0.0
    energy = 0.0
    for j in range(torque_cmd.shape[0]):
        dof = dof_idx[j]
        speed = state[ROTOR_SPEED, j] if backlash else qvel[dof]
        _motor(j, _driver(j, torque_cmd[j], speed, bank), speed, bank)
        torque = out[OUT_MOTOR_TORQUE, j]
        applied = torque
        if backlash:
            torque, applied = _gear(j, torque, bank)
        out[OUT_TORQUE, j] = torque
        ctrl[actuator_ids[j]] = applied
        smooth[dof] += applied
        energy += max(out[OUT_POWER, j], 0.0) * p[DT]
    return energy, np.count_nonzero(flags[FLAG_SATURATED])


@njit(cache=True, inline="always")
def _gear(j, motor_torque, bank):
    """Torques [N·m] through gear j over this step: (the motor's, applied to the joint): the motor
    torque when engaged, zero when free (the rotor then turns under the motor torque alone); the
    applied one adds an engagement's impulse (the rotor's momentum meeting the link, an inertial
    torque like the armature's, so not counted as the motor's)."""
    p, state = bank.p, bank.state
    if state[GEAR_SIDE, j] != 0.0:
        torque = motor_torque
        applied = motor_torque + state[IMPULSE, j]
        state[IMPULSE, j] = 0.0
    else:
        torque = applied = 0.0
        state[ROTOR_SPEED, j] += p[DT] * motor_torque / p[ROTOR_J]
        state[ROTOR_ANGLE, j] += p[DT] * state[ROTOR_SPEED, j]
    state[APPLIED_PREV, j] = applied
    return torque, applied


@njit(cache=True)
def _prepare(bank, joints):
    """Gear modes for the coming step and the joints' armature (J_m engaged, 0 free)."""
    p, state = bank.p, bank.state
    qpos, qvel, qpos_idx, dof_idx, armature = joints.qpos, joints.qvel, joints.qpos_idx, joints.dof_idx, joints.armature
    for j in range(dof_idx.shape[0]):
        link_speed = qvel[dof_idx[j]]
        state[GEAR_SIDE, j], state[ROTOR_ANGLE, j], state[ROTOR_SPEED, j], state[IMPULSE, j] = engage_or_separate(
            state[GEAR_SIDE, j], state[ROTOR_ANGLE, j], state[ROTOR_SPEED, j], qpos[qpos_idx[j]], link_speed,
            state[LINK_SPEED_PREV, j], state[APPLIED_PREV, j], p[HALF_BAND], p[ROTOR_J], p[DT],
        )
        state[LINK_SPEED_PREV, j] = link_speed
        armature[dof_idx[j]] = p[ROTOR_J] if state[GEAR_SIDE, j] != 0.0 else 0.0


@njit(cache=True)
def _bank_step(torque_cmd, speed, bank):
    for j in range(torque_cmd.shape[0]):
        _motor(j, _driver(j, torque_cmd[j], speed[j], bank), speed[j], bank)
        bank.out[OUT_TORQUE, j] = bank.out[OUT_MOTOR_TORQUE, j]


@njit(cache=True)
def _apply_voltage(voltage, speed, bank):
    for j in range(voltage.shape[0]):
        _motor(j, voltage[j], speed[j], bank)
        bank.out[OUT_TORQUE, j] = bank.out[OUT_MOTOR_TORQUE, j]


@njit(cache=True, inline="always")
def _driver(j, torque_cmd, speed, bank):
    """Voltage [V] for motor j: current command clip(τ/(Kt N), ±I_max), lagged if on, then
    V = R0·i + Ke N ω clipped to ±V_max; writes the current command and the saturation flag."""
    p, state, out, flags = bank.p, bank.state, bank.out, bank.flags
    current = min(max(torque_cmd / p[TORQUE_PER_AMP], -p[I_MAX]), p[I_MAX])
    if p[LAG_ON] > 0.0:
        lagged = state[LAGGED, j]
        state[LAGGED, j] = current + (lagged - current) * p[LAG_DECAY]
        current = current + (lagged - current) * p[LAG_MEAN]  # the lag's mean over the step
    out[OUT_CURRENT_CMD, j] = current
    v = p[R0] * current + p[EMF_PER_RAD] * speed
    flags[FLAG_SATURATED, j] = abs(v) > p[V_MAX]
    return min(max(v, -p[V_MAX]), p[V_MAX])


@njit(cache=True, inline="always")
def _motor(j, voltage, speed, bank):
    """Exact zero-order-hold step of L di/dt = V - R i - Ke N ω for motor j, then hysteresis
    (the PlayTable bank.hyst, the motor's play states bank.plays[j] (K,) [A]), torque, power and
    winding temperature; writes state and outputs."""
    p, state, out, flags = bank.p, bank.state, bank.out, bank.flags
    thermal = p[THERMAL_ON] > 0.0
    resistance, decay, mean_weight = p[R0], p[DECAY], p[MEAN_WEIGHT]
    if thermal:
        resistance = winding_resistance(p[R0], state[TEMPERATURE, j], p[T_REFERENCE], p[ALPHA])
        tau_e = p[INDUCTANCE] / resistance
        decay = exp(-p[DT] / tau_e)
        mean_weight = tau_e / p[DT] * (1.0 - decay)
    steady = (voltage - p[EMF_PER_RAD] * speed) / resistance
    mean = steady + (state[CURRENT, j] - steady) * mean_weight
    state[CURRENT, j] = steady + (state[CURRENT, j] - steady) * decay
    magnetising = torque_current(bank.hyst, mean, bank.plays[j])
    out[OUT_VOLTAGE, j], out[OUT_CURRENT, j], out[OUT_POWER, j] = voltage, mean, voltage * mean
    out[OUT_MOTOR_TORQUE, j] = state[TORQUE_SCALE, j] * p[TORQUE_PER_AMP] * magnetising
    if thermal:
        temp = thermal_step(state[TEMPERATURE, j], mean * mean, p[R0], p[DT], p[C_TH], p[R_TH], p[T_AMBIENT],
                            p[T_REFERENCE], p[ALPHA])
        state[TEMPERATURE, j] = temp
        hot = temp > p[T_WARN]
        if hot and not flags[FLAG_OVERHEATED, j]:
            bank.onsets[j] += 1
        flags[FLAG_OVERHEATED, j] = hot
