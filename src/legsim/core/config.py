"""The run configuration: every key, its default, its unit and its allowed range.

A scenario TOML file and ``--set dotted.key=value`` overrides are validated into a frozen
:class:`Config`. Each field carries its unit in ``json_schema_extra["unit"]`` so that
``legsim config`` can print it as a comment. Defaults are the seeds' values where they give one
(contact: seed 000 §3.1.2; rates: seed 001 §6.2) and a ~12 kg quadruped otherwise.
"""

from typing import Annotated, Literal

from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict, model_validator

Num = Annotated[float, Strict(), AllowInfNan(False)]  # int or float, finite; no strings or bools
Int = Annotated[int, Strict()]
Bool = Annotated[bool, Strict()]
Range = tuple[Num, Num]


def field(default, unit: str, doc: str, **constraints):
    """A config field with a unit (printed by ``legsim config``) and numeric constraints."""
    return Field(default, description=doc, json_schema_extra={"unit": unit}, **constraints)


class Section(BaseModel):
    """Base of every config table: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def _check_multiple(name: str, dt: float, base_name: str, base_dt: float) -> None:
    ratio = dt / base_dt
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
        raise ValueError(
            f"{name} = {dt:g} s must be a whole multiple of {base_name} = {base_dt:g} s "
            f"(e.g. {base_dt * max(1, round(ratio)):g})"
        )


def _check_range(name: str, bounds: tuple[float, float]) -> None:
    if not bounds[0] < bounds[1]:
        raise ValueError(f"{name} = {list(bounds)} must be [low, high] with low < high")


class SimConfig(Section):
    duration_s: Num = field(10.0, "s", "simulated time", gt=0, le=3600)
    physics_dt: Num = field(0.001, "s", "physics step (MuJoCo + contact layer + motors)", gt=0, le=0.005)
    control_dt: Num = field(0.001, "s", "joint controller period (1 kHz, seed 001 §6.2)", gt=0, le=0.1)
    planner_dt: Num = field(0.01, "s", "gait planner period (100 Hz, seed 001 §6.2)", gt=0, le=0.5)
    log_dt: Num = field(0.005, "s", "time-series logging period (200 Hz)", gt=0, le=1.0)
    seed: Int = field(0, "-", "seed of the run's numpy Generator", ge=0)

    @model_validator(mode="after")
    def _rates_divide(self):
        _check_multiple("sim.control_dt", self.control_dt, "sim.physics_dt", self.physics_dt)
        _check_multiple("sim.planner_dt", self.planner_dt, "sim.control_dt", self.control_dt)
        _check_multiple("sim.log_dt", self.log_dt, "sim.physics_dt", self.physics_dt)
        _check_multiple("sim.duration_s", self.duration_s, "sim.physics_dt", self.physics_dt)
        return self


class RobotConfig(Section):
    body_mass: Num = field(6.5, "kg", "trunk mass (box inertia)", gt=0, le=500)
    body_size: tuple[Num, Num, Num] = field((0.40, 0.20, 0.10), "m", "trunk box length, width, height")
    hip_offset_x: Num = field(0.19, "m", "abad axis position from trunk centre along x", gt=0, le=2)
    hip_offset_y: Num = field(0.05, "m", "abad axis position from trunk centre along y", ge=0, le=1)
    abad_link_length: Num = field(0.08, "m", "lateral offset from abad axis to hip pitch axis", gt=0, le=1)
    thigh_length: Num = field(0.20, "m", "hip pitch axis to knee axis", gt=0, le=2)
    shank_length: Num = field(0.20, "m", "knee axis to foot centre", gt=0, le=2)
    abad_link_mass: Num = field(0.55, "kg", "abad link (hip motor housing) mass, cylinder inertia", gt=0, le=50)
    thigh_mass: Num = field(0.70, "kg", "thigh mass, cylinder inertia (drawn as a capsule)", gt=0, le=50)
    shank_mass: Num = field(0.15, "kg", "shank mass incl. foot, cylinder inertia (drawn as a capsule)", gt=0, le=50)
    abad_link_radius: Num = field(0.04, "m", "abad link cylinder radius", gt=0, le=0.5)
    thigh_radius: Num = field(0.022, "m", "thigh radius", gt=0, le=0.5)
    shank_radius: Num = field(0.012, "m", "shank radius", gt=0, le=0.5)
    foot_radius: Num = field(0.02, "m", "spherical foot radius (contact point)", gt=0, le=0.2)
    abad_range_rad: Range = field((-0.8, 0.8), "rad", "abad joint range; + moves the foot to +y")
    hip_range_rad: Range = field((-1.6, 2.6), "rad", "hip pitch range; + swings the foot backwards")
    knee_range_rad: Range = field((-2.7, -0.5), "rad", "knee range; negative = knee bent backwards")
    rotor_inertia: Num = field(6.0e-5, "kg*m^2", "motor rotor inertia (reflected as I*gear^2)", ge=0, le=1)
    gear_ratio: Num = field(9.0, "-", "joint gear reduction (joint speed = motor speed / gear)", gt=0, le=500)

    @model_validator(mode="after")
    def _ranges(self):
        for name in ("abad_range_rad", "hip_range_rad", "knee_range_rad"):
            _check_range(f"robot.{name}", getattr(self, name))
        if any(v <= 0 for v in self.body_size):
            raise ValueError(f"robot.body_size = {list(self.body_size)} must be three lengths > 0 [m]")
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

    @model_validator(mode="after")
    def _friction_order(self):
        if self.mu_dynamic > self.mu_static:
            raise ValueError(
                f"contact.mu_dynamic = {self.mu_dynamic:g} must not exceed contact.mu_static = {self.mu_static:g}"
            )
        return self


class TerrainConfig(Section):
    kind: Literal["plane"] = field("plane", "-", "terrain model (plane; inclined by slope_deg)")
    slope_deg: Num = field(0.0, "deg", "incline about y: the ground rises along +x", ge=-45, le=45)


class MotorConfig(Section):
    resistance: Num = field(0.6, "ohm", "armature resistance R", gt=0, le=100)
    inductance: Num = field(5.0e-4, "H", "armature inductance L (seed 000 §3.1.3)", gt=0, le=1)
    kt: Num = field(0.125, "N*m/A", "motor torque constant Kt (motor side)", gt=0, le=10)
    ke: Num = field(0.125, "V*s/rad", "back-EMF constant Ke (motor side)", gt=0, le=10)
    supply_voltage: Num = field(24.0, "V", "driver supply voltage limit +-V", gt=0, le=1000)
    current_limit: Num = field(28.0, "A", "driver current limit +-I", gt=0, le=1000)


class PidConfig(Section):
    kp: Num | tuple[Num, Num, Num] = field(80.0, "N*m/rad", "proportional gain (scalar or abad, hip, knee)")
    ki: Num | tuple[Num, Num, Num] = field(0.0, "N*m/(rad*s)", "integral gain (scalar or per joint kind)")
    kd: Num | tuple[Num, Num, Num] = field(1.5, "N*m*s/rad", "derivative gain (scalar or per joint kind)")
    derivative_filter_hz: Num = field(100.0, "Hz", "first-order filter cutoff on the measured rate", gt=0)
    integral_limit: Num = field(5.0, "N*m", "bound on the integral term", ge=0)
    torque_limit: Num | None = field(None, "N*m", "output saturation; unset: the motors' Kt*gear*I_max", gt=0)
    anti_windup: Literal["clamping", "back_calculation"] = field("clamping", "-", "integrator anti-windup")
    back_calculation_gain: Num = field(10.0, "1/s", "tracking gain for back-calculation", gt=0)

    @model_validator(mode="after")
    def _gains_non_negative(self):
        for name in ("kp", "ki", "kd"):
            values = getattr(self, name)
            if min(values if isinstance(values, tuple) else (values,)) < 0:
                raise ValueError(f"control.pid.{name} must be >= 0, got {values}")
        return self


class ControlConfig(Section):
    joint: Literal["pid"] = field("pid", "-", "joint controller")
    feedforward: Literal["none", "gravity"] = field(
        "gravity", "-", "feed-forward: bias C*qd+G of the legs plus weight support of stance feet"
    )
    pid: PidConfig = PidConfig()


class GaitConfig(Section):
    kind: Literal["trot"] = field("trot", "-", "gait (diagonal pairs in phase)")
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
    contact: ContactConfig = ContactConfig()
    terrain: TerrainConfig = TerrainConfig()
    motor: MotorConfig = MotorConfig()
    control: ControlConfig = ControlConfig()
    gait: GaitConfig = GaitConfig()
    command: CommandConfig = CommandConfig()
    fall: FallConfig = FallConfig()

    @model_validator(mode="after")
    def _body_height_reachable(self):
        leg_reach = self.robot.thigh_length + self.robot.shank_length
        if self.gait.body_height >= leg_reach + self.robot.foot_radius:
            raise ValueError(
                f"gait.body_height = {self.gait.body_height:g} m must be below the leg reach "
                f"{leg_reach + self.robot.foot_radius:g} m (thigh + shank + foot radius)"
            )
        return self
