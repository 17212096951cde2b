"""``control``: the joint controller (one of CONTROLLERS, each with its own table), its feed-forward,
velocity source, delay compensation and the safety monitor."""

from typing import Literal, Mapping

from pydantic import BaseModel, model_validator

from legsim.core.config.base import (
    Bool,
    Int,
    Num,
    Range,
    Section,
    check_range,
    field,
)
from legsim.core.layout import QUADRUPED, RobotLayout

PerKind = Num | tuple[Num, ...]  # one value for every joint, or one per joint kind of the robot (core/layout.py)


def per_kind_values(control: BaseModel) -> list[tuple[str, object]]:
    """(dotted key, value) of every per-kind field in the control table and its sub-tables."""
    found = []
    for name, info in type(control).model_fields.items():
        value = getattr(control, name)
        if info.annotation is PerKind:
            found.append((f"control.{name}", value))
        elif isinstance(value, BaseModel):
            found += [(f"control.{name}.{key.removeprefix('control.')}", v) for key, v in per_kind_values(value)]
    return found

# The joint controllers, the one list of them: control.joint's allowed values, control.hybrid's
# (every one but hybrid itself), `legsim compare --controllers`, `legsim analyze joint` and the
# builders of sim/controllers.py (check_builders) all come from it. control.<name> holds each one's
# parameters.
CONTROLLERS = {
    "pid": "PID per joint",
    "smc": "sliding mode per joint",
    "task_smc": "sliding mode on each foot's position",
    "adrc": "active disturbance rejection: ESO + PD",
    "fopid": "fractional-order PID",
    "hybrid": "one controller walking, another standing",
}
HYBRID_PARTS = tuple(name for name in CONTROLLERS if name != "hybrid")
QUADRUPED_ONLY = ("task_smc",)  # controllers on the quadruped's foot positions (its leg kinematics)
# control.numeric: the number formats a joint controller's arithmetic runs in (docs/fixed-point.md)
NUMERIC_FORMATS = ("float64", "float32", "q15", "q31")
REDUCED_NUMERIC = ("pid", "fopid")  # the controllers that run in all of them (fopid: Grünwald-Letnikov)
C_EXPORTABLE = ("pid", "smc", "adrc", "fopid")  # controllers with a C export (control/codegen/, docs/deploy.md)


def controllers_for(layout: RobotLayout) -> list[str]:
    """The controllers a robot of ``layout`` takes: all but QUADRUPED_ONLY off the quadruped."""
    return [name for name in CONTROLLERS if layout is QUADRUPED or name not in QUADRUPED_ONLY]
ControllerName = Literal[tuple(CONTROLLERS)]
HybridPartName = Literal[HYBRID_PARTS]


def check_builders(builders: Mapping[str, object], where: str) -> None:
    """Every controller of CONTROLLERS has a builder in ``builders`` (named ``where`` in the
    message) and every builder a controller; else a RuntimeError (raised at the builders' import)."""
    unbuilt = [name for name in CONTROLLERS if name not in builders]
    unlisted = [name for name in builders if name not in CONTROLLERS]
    if unbuilt or unlisted:
        raise RuntimeError(f"{where} does not match core/config/control.py CONTROLLERS: "
                           f"no builder for {unbuilt}, builders not in CONTROLLERS: {unlisted}")  # fmt: skip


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
    kp: PerKind = field((80.0, 80.0, 60.0), "N*m/rad", "proportional gain (scalar or one per joint kind: abad, hip, knee on a quadruped)")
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
    walking: HybridPartName = field("smc", "-", "controller while walking")
    standing: HybridPartName = field("pid", "-", "controller while standing")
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


class ControlConfig(Section):
    joint: ControllerName = field("pid", "-", "joint controller: " + " | ".join(CONTROLLERS))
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
    numeric: Literal[NUMERIC_FORMATS] = field(
        "float64", "-", "arithmetic of the joint controller: float64 | float32 | q15 | q31 (fixed point as "
        "CMSIS-DSP; pid and fopid with grunwald_letnikov)"
    )
    implementation: Literal["python", "c"] = field(
        "python", "-", "run the joint controller as the Python model, or as its C export compiled by the host cc "
        "(software in the loop; pid, smc, adrc, fopid without delay compensation or gain schedule)"
    )
    pid: PidConfig = PidConfig()
    smc: SmcConfig = SmcConfig()
    task_smc: TaskSmcConfig = TaskSmcConfig()
    adrc: AdrcConfig = AdrcConfig()
    fopid: FopidConfig = FopidConfig()
    hybrid: HybridConfig = HybridConfig()
    eso: EsoConfig = EsoConfig()
    safety: SafetyConfig = SafetyConfig()

    @model_validator(mode="after")
    def _c_exportable(self):
        if self.implementation != "c":
            return self
        if self.joint not in C_EXPORTABLE:
            raise ValueError(f"control.implementation = \"c\": control.joint = {self.joint} has no C export; "
                             f"allowed: {', '.join(C_EXPORTABLE)}")
        if self.delay_compensation != "none" or self.pid.schedule.enabled:
            raise ValueError("control.implementation = \"c\" needs control.delay_compensation = \"none\" and "
                             "control.pid.schedule.enabled = false (neither has a C export)")
        return self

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
    def _numeric_supported(self):
        numeric = self.numeric
        if numeric == "float64":
            return self
        head = f'control.numeric = "{numeric}"'
        if self.joint not in REDUCED_NUMERIC:
            raise ValueError(f'{head}: control.joint = "{self.joint}" runs in float64 only ({numeric} is available '
                             f"for {', '.join(REDUCED_NUMERIC)})")
        if self.joint == "fopid" and self.fopid.method != "grunwald_letnikov":
            raise ValueError(f'{head}: control.fopid.method = "{self.fopid.method}" runs in float64 only '
                             '(grunwald_letnikov runs in every format)')
        if self.joint == "pid" and self.pid.schedule.enabled:
            raise ValueError(f"{head}: control.pid.schedule runs in float64 only (the gains are fixed numbers in "
                             "the other formats)")
        return self

    @model_validator(mode="after")
    def _hybrid_differs(self):
        if self.joint == "hybrid" and self.hybrid.walking == self.hybrid.standing:
            raise ValueError("control.hybrid.walking and control.hybrid.standing must name different controllers")
        return self
