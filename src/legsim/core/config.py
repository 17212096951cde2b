"""The run configuration: every key, its default, its unit and its allowed range.

A scenario TOML file and ``--set dotted.key=value`` overrides are validated into a frozen
:class:`Config`. Each field carries its unit in ``json_schema_extra["unit"]`` so that
``legsim config`` can print it as a comment. Defaults are the seeds' values where they give one
(contact: seed 000 §3.1.2; rates: seed 001 §6.2) and a ~12 kg quadruped otherwise.
"""

from typing import Literal

import numpy as np
from pydantic import BaseModel, model_validator

from legsim.core.config_actuator import ActuatorConfig
from legsim.core.config_base import (
    MAX_SEED,
    MIN_LENGTH_M,
    MIN_MASS_KG,
    Bool,
    Int,
    Num,
    Range,
    Section,
    check_lengths,
    check_path,
    check_multiple,
    check_range,
    field,
)
from legsim.core.config_biped import BipedConfig
from legsim.core.config_bus import BusesConfig
from legsim.core.config_estimator import EstimationConfig, check_estimator_rate
from legsim.core.config_faults import FaultConfig, RandomFaultsConfig
from legsim.core.config_monitor import CondMonitorConfig
from legsim.core.config_robot_file import RobotFileConfig
from legsim.core.config_sensors import SensorsConfig, check_sensor_rates
from legsim.core.config_terrain import TerrainConfig, merge_material
from legsim.core.random_faults import random_faults


MIN_PHYSICS_DT_S = 1e-5  # [s] 100 000 steps per simulated second
MAX_PHYSICS_STEPS = 10**8  # physics steps of one run: hours of wall time at tens of thousands of steps per second
MAX_LOG_ROWS = 2_000_000  # logged rows of one run: ~180 float64 columns each, about 3 GB held in memory


class SimConfig(Section):
    duration_s: Num = field(10.0, "s", "simulated time", gt=0, le=3600)
    physics_dt: Num = field(
        0.001, "s", "physics step (MuJoCo + contact layer + motors)", ge=MIN_PHYSICS_DT_S, le=0.005
    )
    control_dt: Num = field(0.001, "s", "joint controller period (1 kHz, seed 001 §6.2)", gt=0, le=0.1)
    planner_dt: Num = field(0.01, "s", "gait planner period (100 Hz, seed 001 §6.2)", gt=0, le=0.5)
    log_dt: Num = field(0.005, "s", "time-series logging period (200 Hz)", gt=0, le=1.0)
    seed: Int = field(0, "-", "seed of the run's numpy Generator", ge=0, le=MAX_SEED)

    @model_validator(mode="after")
    def _rates_divide(self):
        check_multiple("sim.control_dt", self.control_dt, "sim.physics_dt", self.physics_dt)
        check_multiple("sim.planner_dt", self.planner_dt, "sim.control_dt", self.control_dt)
        check_multiple("sim.log_dt", self.log_dt, "sim.physics_dt", self.physics_dt)
        check_multiple("sim.duration_s", self.duration_s, "sim.physics_dt", self.physics_dt)
        return self

    @model_validator(mode="after")
    def _run_fits(self):
        steps, rows = round(self.duration_s / self.physics_dt), round(self.duration_s / self.log_dt)
        if steps > MAX_PHYSICS_STEPS:
            raise ValueError(
                f"sim.duration_s / sim.physics_dt = {self.duration_s:g} s / {self.physics_dt:g} s = {steps:.3g} "
                f"physics steps, more than {MAX_PHYSICS_STEPS:.0e}: shorten the run or raise sim.physics_dt"
            )
        if rows > MAX_LOG_ROWS:
            raise ValueError(
                f"sim.duration_s / sim.log_dt = {self.duration_s:g} s / {self.log_dt:g} s = {rows:.3g} logged rows, "
                f"more than {MAX_LOG_ROWS:.0e} (about 3 GB): shorten the run or raise sim.log_dt"
            )
        return self


class RobotConfig(Section):
    source: str = field("builtin:quadruped", "-", "robot: builtin:<name> (legsim robots) or a .urdf/.xml path")
    body_mass: Num = field(6.5, "kg", "trunk mass (box inertia)", ge=MIN_MASS_KG, le=500)
    body_size: tuple[Num, Num, Num] = field((0.40, 0.20, 0.10), "m", "trunk box length, width, height")
    hip_offset_x: Num = field(0.19, "m", "abad axis position from trunk centre along x", ge=MIN_LENGTH_M, le=2)
    hip_offset_y: Num = field(0.05, "m", "abad axis position from trunk centre along y", ge=0, le=1)
    abad_link_length: Num = field(0.08, "m", "lateral offset from abad axis to hip pitch axis", ge=MIN_LENGTH_M, le=1)
    thigh_length: Num = field(0.20, "m", "hip pitch axis to knee axis", ge=MIN_LENGTH_M, le=2)
    shank_length: Num = field(0.20, "m", "knee axis to foot centre", ge=MIN_LENGTH_M, le=2)
    abad_link_mass: Num = field(0.55, "kg", "abad link (hip motor housing) mass, cylinder inertia", ge=MIN_MASS_KG, le=50)
    thigh_mass: Num = field(0.70, "kg", "thigh mass, cylinder inertia (drawn as a capsule)", ge=MIN_MASS_KG, le=50)
    shank_mass: Num = field(0.15, "kg", "shank mass incl. foot, cylinder inertia (drawn as a capsule)", ge=MIN_MASS_KG, le=50)
    abad_link_radius: Num = field(0.04, "m", "abad link cylinder radius", ge=MIN_LENGTH_M, le=0.5)
    thigh_radius: Num = field(0.022, "m", "thigh radius", ge=MIN_LENGTH_M, le=0.5)
    shank_radius: Num = field(0.012, "m", "shank radius", ge=MIN_LENGTH_M, le=0.5)
    foot_radius: Num = field(0.02, "m", "spherical foot radius (contact point)", ge=MIN_LENGTH_M, le=0.2)
    abad_range_rad: Range = field((-0.8, 0.8), "rad", "abad joint range; + moves the foot to +y")
    hip_range_rad: Range = field((-1.6, 2.6), "rad", "hip pitch range; + swings the foot backwards")
    knee_range_rad: Range = field((-2.7, -0.5), "rad", "knee range; negative = knee bent backwards")
    rotor_inertia: Num = field(6.0e-5, "kg*m^2", "motor rotor inertia (reflected as I*gear^2)", ge=0, le=1)
    gear_ratio: Num = field(9.0, "-", "joint gear reduction (joint speed = motor speed / gear)", gt=0, le=500)

    @model_validator(mode="after")
    def _ranges(self):
        check_path("robot.source", self.source)
        for name in ("abad_range_rad", "hip_range_rad", "knee_range_rad"):
            check_range(f"robot.{name}", getattr(self, name))
        check_lengths("robot.body_size", self.body_size)
        if self.knee_range_rad[1] >= 0:
            raise ValueError("robot.knee_range_rad must stay negative (knee bent backwards), e.g. [-2.7, -0.5]")
        return self


class ContactConfig(Section):
    stiffness: Num = field(1.2e5, "N/m", "Kelvin-Voigt normal stiffness k", gt=0, le=1e8)
    damping: Num = field(1.2e3, "N*s/m", "Kelvin-Voigt normal damping c", ge=0, le=1e6)
    mu_static: Num = field(1.2, "-", "static (breakaway) friction coefficient", ge=0, le=5)
    mu_dynamic: Num = field(0.8, "-", "dynamic (sliding) friction coefficient", ge=0, le=5)
    tangential_stiffness: Num = field(1.2e5, "N/m", "stiction anchor spring stiffness", gt=0, le=1e8)
    tangential_damping: Num = field(1.2e3, "N*s/m", "stiction anchor spring damping", ge=0, le=1e6)
    stick_speed: Num = field(1e-3, "m/s", "sliding speed below which a foot may stick again", gt=0, le=1)
    transition_depth: Num = field(
        0.0, "m", "penetration over which the normal stiffness ramps in from 0 to k (0: at once)", ge=0, le=0.05
    )

    @model_validator(mode="after")
    def _friction_order(self):
        if self.mu_dynamic > self.mu_static:
            raise ValueError(
                f"contact.mu_dynamic = {self.mu_dynamic:g} must not exceed contact.mu_static = {self.mu_static:g}"
            )
        return self


class MotorConfig(Section):
    resistance: Num = field(0.6, "ohm", "armature resistance R", gt=0, le=100)
    inductance: Num = field(5.0e-4, "H", "armature inductance L (seed 000 §3.1.3)", gt=0, le=1)
    kt: Num = field(0.125, "N*m/A", "motor torque constant Kt (motor side)", gt=0, le=10)
    ke: Num = field(0.125, "V*s/rad", "back-EMF constant Ke (motor side)", gt=0, le=10)
    supply_voltage: Num = field(24.0, "V", "driver supply voltage limit +-V", gt=0, le=1000)
    current_limit: Num = field(28.0, "A", "driver current limit +-I", gt=0, le=1000)


PerKind = Num | tuple[Num, Num, Num]  # one value for every joint, or (abad, hip, knee)


def _non_negative(section: str, model: BaseModel, names: tuple[str, ...]) -> None:
    for name in names:
        values = getattr(model, name)
        if min(values if isinstance(values, tuple) else (values,)) < 0:
            raise ValueError(f"control.{section}.{name} must be >= 0, got {values}")


def _positive(section: str, model: BaseModel, names: tuple[str, ...]) -> None:
    for name in names:
        values = getattr(model, name)
        if min(values if isinstance(values, tuple) else (values,)) <= 0:
            raise ValueError(f"control.{section}.{name} must be > 0, got {values}")


class ScheduleConfig(Section):
    enabled: Bool = field(False, "-", "scale the PID gains from a |pitch| x step-frequency table (seed 003 §4.3)")
    pitch_deg: tuple[Num, ...] = field((0.0, 5.0, 10.0), "deg", "|trunk pitch| breakpoints, increasing")
    step_frequency_hz: tuple[Num, ...] = field((1.0, 2.5), "Hz", "step-frequency breakpoints, increasing")
    kp_scale: tuple[tuple[Num, ...], ...] = field(((1.0, 1.0), (1.0, 1.0), (1.0, 1.0)), "-", "kp factors, pitch x frequency")
    ki_scale: tuple[tuple[Num, ...], ...] = field(((1.0, 1.0), (1.0, 1.0), (1.0, 1.0)), "-", "ki factors, pitch x frequency")
    kd_scale: tuple[tuple[Num, ...], ...] = field(((1.0, 1.0), (1.0, 1.0), (1.0, 1.0)), "-", "kd factors, pitch x frequency")

    @model_validator(mode="after")
    def _table_shapes(self):
        for name, axis in (("pitch_deg", self.pitch_deg), ("step_frequency_hz", self.step_frequency_hz)):
            if not axis or any(b <= a for a, b in zip(axis, axis[1:])):
                raise ValueError(f"control.pid.schedule.{name} = {list(axis)} must be strictly increasing")
        rows, cols = len(self.pitch_deg), len(self.step_frequency_hz)
        for name in ("kp_scale", "ki_scale", "kd_scale"):
            table = getattr(self, name)
            if len(table) != rows or any(len(r) != cols for r in table):
                raise ValueError(
                    f"control.pid.schedule.{name} must be {rows} rows (pitch_deg) of {cols} values (step_frequency_hz)"
                )
            if any(v < 0 for r in table for v in r):
                raise ValueError(f"control.pid.schedule.{name} factors must be >= 0")
        return self


class PidConfig(Section):
    kp: PerKind = field((80.0, 80.0, 60.0), "N*m/rad", "proportional gain (scalar or abad, hip, knee)")
    ki: PerKind = field(0.0, "N*m/(rad*s)", "integral gain (scalar or per joint kind)")
    kd: PerKind = field((2.0, 2.0, 1.0), "N*m*s/rad", "derivative gain (scalar or per joint kind)")
    derivative_on: Literal["error", "measurement"] = field(
        "error", "-", "D on the error kd*(qd_ref - qd), or on the measurement -kd*qd"
    )
    derivative_filter_hz: Num | None = field(
        None, "Hz", "Butterworth cutoff on the rate in the D term; 0: off; unset: 0.4 x the control rate (400 Hz)", ge=0
    )
    derivative_filter_order: Int = field(2, "-", "Butterworth order of the D-term filter", ge=1, le=8)
    integral_limit: Num = field(5.0, "N*m", "bound on the integral term (seed 003 §4.1)", ge=0)
    integral_separation_rad: Num = field(
        0.15, "rad", "integrator off while |e| exceeds this, bumpless on re-entry (e.g. 10: always on)", gt=0
    )
    anti_windup: Literal["none", "clamping", "back_calculation"] = field("clamping", "-", "integrator anti-windup")
    back_calculation_gain: Num = field(10.0, "1/s", "tracking gain for back-calculation", gt=0)
    schedule: ScheduleConfig = ScheduleConfig()

    @model_validator(mode="after")
    def _gains_non_negative(self):
        _non_negative("pid", self, ("kp", "ki", "kd"))
        return self


class SmcConfig(Section):
    lam: PerKind = field((50.0, 50.0, 80.0), "1/s", "sliding surface s = de + lam*e (scalar or abad, hip, knee)")
    k1: PerKind = field((50.0, 50.0, 80.0), "1/s", "linear reaching gain in ds/dt = -k1*s - k2*sat(s/phi)")
    k2: PerKind = field(5.0, "rad/s^2", "switching gain (initial value when adaptive)")
    boundary_layer: Num = field(0.5, "rad/s", "phi in sat(s/phi); 0: sign(s)", ge=0)
    switching_rate_limit: Num = field(50.0, "N*m/s", "slope bound on the switching torque (seed 002 §3)", gt=0)
    adaptive: Bool = field(False, "-", "adapt k2 by dk2/dt = gamma*|s|")
    gamma: Num = field(100.0, "1/s^2", "adaptation rate gamma", ge=0)
    k2_min: Num = field(5.0, "rad/s^2", "lower bound of the adaptive k2", ge=0)
    k2_max: Num = field(50.0, "rad/s^2", "upper bound of the adaptive k2", ge=0)

    @model_validator(mode="after")
    def _bounds(self):
        _non_negative("smc", self, ("lam", "k1", "k2"))
        if self.k2_min > self.k2_max:
            raise ValueError(f"control.smc.k2_min = {self.k2_min:g} must not exceed k2_max = {self.k2_max:g}")
        return self


class TaskSmcConfig(Section):
    lam: Num = field(72.0, "1/s", "foot-space sliding surface s = de + lam*e", ge=0)
    k1: Num = field(70.0, "1/s", "linear reaching gain", ge=0)
    k2: Num = field(0.5, "m/s^2", "switching gain", ge=0)
    boundary_layer: Num = field(0.05, "m/s", "phi in sat(s/phi); 0: sign(s)", ge=0)
    switching_rate_limit: Num = field(50.0, "N/s", "slope bound on the switching force", gt=0)


class AdrcConfig(Section):
    bandwidth_hz: PerKind = field(1.5, "Hz", "controller bandwidth wc: kp = wc^2, kd = 2*wc")
    observer_bandwidth_hz: PerKind = field(
        120.0, "Hz", "ESO bandwidth w0: beta = (3w0, 3w0^2, w0^3); w0 >> wc keeps the integral action small"
    )
    b0_scale: Num = field(1.0, "-", "b0 = b0_scale / (joint inertia at the standing pose)", gt=0)
    input_delay_steps: Int | None = field(
        None, "-", "control steps between a command and its effect on q, told to the ESO; unset: from the buses", ge=0, le=100
    )

    @model_validator(mode="after")
    def _positive(self):
        _positive("adrc", self, ("bandwidth_hz", "observer_bandwidth_hz"))
        return self


class FopidConfig(Section):
    kp: PerKind = field(80.0, "N*m/rad", "proportional gain")
    ki: PerKind = field(0.0, "N*m/(rad*s^lam)", "fractional integral gain")
    kd: PerKind = field(3.5, "N*m*s^mu/rad", "fractional derivative gain")
    lam: Num = field(0.9, "-", "integral order lambda (seed 001 §4.1: 0.88-0.92)", gt=0, le=1.5)
    mu: Num = field(0.85, "-", "derivative order mu (seed 001: alpha = 0.85)", gt=0, lt=1.5)
    method: Literal["grunwald_letnikov", "oustaloup"] = field(
        "grunwald_letnikov", "-", "fractional operator: GL short memory, or Oustaloup IIR"
    )
    memory: Int = field(100, "-", "Grunwald-Letnikov terms N (seed 001 §2)", ge=2, le=100000)
    oustaloup_order: Int = field(5, "-", "Oustaloup order (2*order+1 pole/zero pairs)", ge=1, le=20)
    oustaloup_band_rad_s: Range = field((0.01, 1000.0), "rad/s", "Oustaloup fitting band")
    derivative_on: Literal["error", "measurement"] = field(
        "error", "-", "D^mu of the error, or of the measurement (-q: no kick on reference steps)"
    )
    derivative_filter_hz: Num = field(0.0, "Hz", "first-order low-pass on the D term; 0: off", ge=0)
    integral_limit: Num = field(5.0, "N*m", "bound on the integral term", ge=0)
    anti_windup: Literal["clamping", "back_calculation"] = field("clamping", "-", "integrator anti-windup")
    back_calculation_gain: Num = field(10.0, "1/s", "tracking gain for back-calculation", gt=0)

    @model_validator(mode="after")
    def _checks(self):
        _non_negative("fopid", self, ("kp", "ki", "kd"))
        check_range("control.fopid.oustaloup_band_rad_s", self.oustaloup_band_rad_s)
        if self.oustaloup_band_rad_s[0] <= 0:
            raise ValueError("control.fopid.oustaloup_band_rad_s must be positive frequencies")
        return self


class HybridConfig(Section):
    walking: Literal["pid", "smc", "task_smc", "adrc", "fopid"] = field("smc", "-", "controller while walking")
    standing: Literal["pid", "smc", "task_smc", "adrc", "fopid"] = field("pid", "-", "controller while standing")
    walk_speed: Num = field(0.05, "m/s", "command speed (or yaw rate in rad/s) above which the robot walks", ge=0)
    transfer_s: Num = field(0.05, "s", "bumpless-transfer decay time constant", gt=0)


class EsoConfig(Section):
    bandwidth_hz: Num = field(
        80.0, "Hz", "bandwidth of the ESO that estimates joint velocity (at 40 Hz its lag makes the default "
        "trot's joint loops ring)", gt=0,
    )


class SafetyConfig(Section):
    enabled: Bool = field(True, "-", "stop into damping after repeated limit violations or NaN (seed 001 §6.4)")
    consecutive: Int = field(3, "-", "violating control steps in a row that trip the stop", ge=1)
    position_margin_rad: Num = field(0.05, "rad", "allowed excursion beyond the joint range", ge=0)
    speed_limit_rad_s: Num | None = field(None, "rad/s", "joint speed limit; unset: the motors' no-load speed", gt=0)
    torque_trip: Num | None = field(None, "N*m", "torque command that counts as a violation; unset: off", gt=0)
    damping: Num = field(1.0, "N*m*s/rad", "damping gain of the stop mode, tau = -damping*qd", ge=0)
    leg_failure_response: Literal["lie_down", "none"] = field(
        "lie_down", "-", "when a leg's drivers fail: lie down in a controlled way, or carry on"
    )
    lie_height_m: Num = field(0.15, "m", "trunk centre height the lie-down ends at", gt=0)
    lie_down_s: Num = field(1.0, "s", "duration of the lie-down ramp", gt=0)


JOINT_CONTROLLERS = ("pid", "smc", "task_smc", "adrc", "fopid", "hybrid")


class ControlConfig(Section):
    joint: Literal["pid", "smc", "task_smc", "adrc", "fopid", "hybrid"] = field(
        "pid", "-", "joint controller: pid | smc | task_smc | adrc | fopid | hybrid"
    )
    feedforward: Literal["none", "gravity", "computed_torque"] = field(
        "gravity", "-", "gravity: bias C*qd+G plus weight support of stance feet; computed_torque: + M*qdd_ref"
    )
    motor_feedforward: Bool = field(False, "-", "add the reflected rotor inertia I_rotor*N^2*qdd_ref")
    velocity_source: Literal["difference", "eso"] = field(
        "difference", "-", "joint velocity for the controllers: backward difference of q, or an ESO"
    )
    torque_limit: Num | None = field(None, "N*m", "output saturation; unset: the motors' Kt*gear*I_max", gt=0)
    delay_compensation: Literal["none", "predict", "smith", "lead"] = field(
        "none", "-", "compensation of the loop delay T in the fed-back q: none | predict (q + qd*T) | smith "
        "(Smith predictor) | lead (phase lead advancing q by T)"
    )
    compensated_delay_s: Num | None = field(
        None, "s", "T, the delay compensated; unset: the mean age of the joint-state and command buses' data", ge=0, le=0.1
    )
    smith_model_hz: Num = field(
        3.0, "Hz", "smith: the model's joints hang on a critically damped virtual spring of this frequency, so a "
        "load the ground carries does not build up in the prediction; 0: free joints", ge=0, le=100
    )
    lead_alpha: Num = field(
        0.2, "-", "lead: (1 + T's)/(1 + alpha*T's) with T' = T/(1 - alpha); high-frequency gain 1/alpha", gt=0, lt=1
    )
    backlash_compensation: Bool = field(
        False, "-", "offset q_ref by (b/2)*tanh(tau/0.2 N*m) toward the loaded tooth (motor-side encoders, backlash on)"
    )
    pid: PidConfig = PidConfig()
    smc: SmcConfig = SmcConfig()
    task_smc: TaskSmcConfig = TaskSmcConfig()
    adrc: AdrcConfig = AdrcConfig()
    fopid: FopidConfig = FopidConfig()
    hybrid: HybridConfig = HybridConfig()
    eso: EsoConfig = EsoConfig()
    safety: SafetyConfig = SafetyConfig()

    @model_validator(mode="before")
    @classmethod
    def _migrate_predict_delay(cls, raw):
        """control.predict_delay_s = T (before delay_compensation): T > 0 is delay_compensation =
        "predict" with compensated_delay_s = T, 0 was off; configs saved before still load."""
        if not isinstance(raw, dict) or "predict_delay_s" not in raw:
            return raw
        raw = dict(raw)
        delay_s = raw.pop("predict_delay_s")
        if delay_s == 0:
            return raw
        if raw.get("delay_compensation", "predict") != "predict" or "compensated_delay_s" in raw:
            raise ValueError("control.predict_delay_s is the old name of delay_compensation = \"predict\" with "
                             "compensated_delay_s: give only the new keys")
        return raw | {"delay_compensation": "predict", "compensated_delay_s": delay_s}

    @model_validator(mode="after")
    def _compensation_acts_on_joints(self):
        kinds = {self.joint} | ({self.hybrid.walking, self.hybrid.standing} if self.joint == "hybrid" else set())
        if self.delay_compensation != "none" and "task_smc" in kinds:
            raise ValueError(f"control.delay_compensation = \"{self.delay_compensation}\" corrects joint positions; "
                             "task_smc works on foot positions: use it with pid, smc, adrc, fopid or hybrid of these")
        return self

    @model_validator(mode="after")
    def _hybrid_differs(self):
        if self.joint == "hybrid" and self.hybrid.walking == self.hybrid.standing:
            raise ValueError("control.hybrid.walking and control.hybrid.standing must name different controllers")
        return self


class GaitConfig(Section):
    kind: Literal["trot", "stand"] = field("trot", "-", "trot (diagonal pairs in phase) or stand (all feet down)")
    step_frequency_hz: Num = field(2.5, "Hz", "gait cycles per second", gt=0, le=10)
    duty_factor: Num = field(0.5, "-", "stance fraction of the cycle", gt=0.2, lt=0.95)
    step_height: Num = field(0.06, "m", "swing apex above the lift-off height", ge=0, le=0.5)
    body_height: Num = field(0.27, "m", "commanded trunk centre height above the ground", gt=0, le=2)
    stance_width: Num = field(0.0, "m", "extra lateral foot offset outward from the hip", ge=-0.2, le=0.5)
    raibert_gain: Num = field(0.03, "s", "velocity feedback in foot placement, k in k*(v - v_cmd)", ge=0, le=1)
    max_step_length: Num = field(0.16, "m", "bound on the foot-placement offset from the hip", gt=0, le=1)


class CommandConfig(Section):
    vx: Num = field(0.5, "m/s", "forward velocity command (heading frame)", ge=-3, le=3)
    vy: Num = field(0.0, "m/s", "lateral velocity command (heading frame)", ge=-3, le=3)
    yaw_rate: Num = field(0.0, "rad/s", "yaw rate command", ge=-5, le=5)
    ramp_s: Num = field(1.0, "s", "time to ramp the command up from zero", ge=0, le=60)


class FallConfig(Section):
    enabled: Bool = field(True, "-", "stop the run when the robot falls")
    tilt_deg: Num = field(45.0, "deg", "trunk tilt from the ground normal beyond this counts as a fall", gt=0, le=180)
    min_height: Num = field(0.10, "m", "trunk centre below this height above ground counts as a fall", ge=0)


class Config(Section):
    description: str = field("", "-", "one-line description of the scenario")
    sim: SimConfig = SimConfig()
    robot: RobotConfig = RobotConfig()
    robot_file: RobotFileConfig = RobotFileConfig()
    contact: ContactConfig = ContactConfig()
    terrain: TerrainConfig = TerrainConfig()
    motor: MotorConfig = MotorConfig()
    control: ControlConfig = ControlConfig()
    gait: GaitConfig = GaitConfig()
    command: CommandConfig = CommandConfig()
    fall: FallConfig = FallConfig()
    actuator: ActuatorConfig = ActuatorConfig()
    sensors: SensorsConfig = SensorsConfig()
    buses: BusesConfig = BusesConfig()
    estimation: EstimationConfig = EstimationConfig()
    cond_monitor: CondMonitorConfig = CondMonitorConfig()
    biped: BipedConfig = BipedConfig()
    faults: tuple[FaultConfig, ...] = field((), "-", "scheduled faults and pushes, e.g. [{ at_s = 3.0, kind = \"leg_failure\", leg = \"RL\" }]")
    faults_random: RandomFaultsConfig = RandomFaultsConfig()

    def scheduled_faults(self) -> tuple[FaultConfig, ...]:
        """``faults`` and the ``faults_random`` draws of this run's seed (core/random_faults.py), by start time."""
        drawn = random_faults(self.faults_random, self.sim.seed, self.sim.duration_s)
        return tuple(sorted(self.faults + tuple(FaultConfig.model_validate(f) for f in drawn), key=lambda f: f.at_s))

    @model_validator(mode="before")
    @classmethod
    def _material(cls, raw):
        """terrain.material fills the contact keys not given explicitly (config_terrain)."""
        return merge_material(raw)

    @model_validator(mode="after")
    def _realism_rates(self):
        check_sensor_rates(self.sensors, self.sim.physics_dt)
        check_estimator_rate(self.estimation, self.sim.physics_dt)
        return self

    @model_validator(mode="after")
    def _filters_below_nyquist(self):
        nyquist_hz = 0.5 / self.sim.control_dt
        c = self.control
        for key, freq_hz in (
            ("control.pid.derivative_filter_hz", c.pid.derivative_filter_hz),
            ("control.fopid.derivative_filter_hz", c.fopid.derivative_filter_hz),
        ):
            if freq_hz is not None and freq_hz >= nyquist_hz:
                raise ValueError(
                    f"{key} = {freq_hz:g} Hz must be below the Nyquist frequency {nyquist_hz:g} Hz of sim.control_dt"
                )
        band_top = c.fopid.oustaloup_band_rad_s[1]
        if c.fopid.method == "oustaloup" and band_top >= np.pi / self.sim.control_dt:
            raise ValueError(
                f"control.fopid.oustaloup_band_rad_s upper edge {band_top:g} rad/s must be below "
                f"pi/sim.control_dt = {np.pi / self.sim.control_dt:g} rad/s"
            )
        return self

    @model_validator(mode="after")
    def _body_height_reachable(self):
        leg_reach = self.robot.thigh_length + self.robot.shank_length
        if self.gait.body_height >= leg_reach + self.robot.foot_radius:
            raise ValueError(
                f"gait.body_height = {self.gait.body_height:g} m must be below the leg reach "
                f"{leg_reach + self.robot.foot_radius:g} m (thigh + shank + foot radius)"
            )
        return self

    @model_validator(mode="after")
    def _backlash_compensation_needs_its_gear(self):
        if self.control.backlash_compensation and not (
            self.actuator.backlash.enabled and self.sensors.encoder.enabled and self.sensors.encoder.side == "motor"
        ):
            raise ValueError(
                "control.backlash_compensation = true needs actuator.backlash.enabled = true and motor-side "
                'encoders (sensors.encoder.enabled = true, sensors.encoder.side = "motor")'
            )
        return self
