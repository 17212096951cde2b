"""The `biped` config table: the built-in Nao-class biped (``robot.source = "builtin:biped"``),
its motors and its walking pattern. Defaults: Nao V5-like dimensions and masses (about 5 kg,
0.10 m thigh and shank), the seed 001 modelling notes (torso CG 32 mm low, §3.1; armature
inductance 0.015 H, §3.4; 3.5 N·m joint torque, §6.4)."""

from pydantic import model_validator

from legsim.core.config.base import MIN_LENGTH_M, MIN_MASS_KG, Num, Section, check_lengths, field


class BipedConfig(Section):
    torso_mass: Num = field(2.64, "kg", "torso incl. head and arms (one rigid body)", ge=MIN_MASS_KG, le=100)
    torso_size: tuple[Num, Num, Num] = field((0.10, 0.14, 0.18), "m", "torso box edge lengths")
    torso_com_offset_z: Num = field(-0.032, "m", "measured CG offset from the torso box centre (seed 001 §3.1)", ge=-0.2, le=0.2)
    hip_offset_y: Num = field(0.05, "m", "hip joint centre from the torso mid-plane", ge=MIN_LENGTH_M, le=0.5)
    hip_offset_z: Num = field(0.085, "m", "hip joint centre below the torso frame origin", ge=MIN_LENGTH_M, le=0.5)
    thigh_length: Num = field(0.10, "m", "hip to knee", ge=MIN_LENGTH_M, le=1)
    shank_length: Num = field(0.1029, "m", "knee to ankle", ge=MIN_LENGTH_M, le=1)
    ankle_height: Num = field(0.04519, "m", "ankle joint centre above the sole", ge=MIN_LENGTH_M, le=0.3)
    foot_length: Num = field(0.16, "m", "rectangular sole length (x)", ge=MIN_LENGTH_M, le=0.5)
    foot_width: Num = field(0.09, "m", "rectangular sole width (y)", ge=MIN_LENGTH_M, le=0.5)
    hip_link_mass: Num = field(0.21, "kg", "hip yaw + roll links, per leg", ge=MIN_MASS_KG, le=20)
    thigh_mass: Num = field(0.39, "kg", "thigh, per leg (cylinder inertia)", ge=MIN_MASS_KG, le=20)
    thigh_inertia_scale: Num = field(1.0, "-", "factor on the thigh's inertia (robustness studies)", ge=0.01, le=10)
    shank_mass: Num = field(0.29, "kg", "shank, per leg (cylinder inertia)", ge=MIN_MASS_KG, le=20)
    foot_mass: Num = field(0.29, "kg", "ankle link + foot, per leg (box inertia)", ge=MIN_MASS_KG, le=20)
    link_radius: Num = field(0.025, "m", "thigh and shank cylinder radius", ge=MIN_LENGTH_M, le=0.2)
    contact_radius: Num = field(0.004, "m", "radius of the four sole-corner contact points", ge=MIN_LENGTH_M, le=0.05)
    gear_ratio: Num = field(130.0, "-", "joint gear reduction", gt=0, le=1000)
    rotor_inertia: Num = field(1.0e-7, "kg*m^2", "rotor inertia (reflected as I*gear^2)", ge=0, le=1e-3)
    resistance: Num = field(4.97, "ohm", "armature resistance", gt=0, le=100)
    inductance: Num = field(0.015, "H", "armature inductance (seed 001 §3.4)", gt=0, le=1)
    kt: Num = field(0.0107, "N*m/A", "torque constant (motor side)", gt=0, le=1)
    supply_voltage: Num = field(21.6, "V", "driver supply", gt=0, le=100)
    torque_limit: Num = field(3.5, "N*m", "joint torque limit (driver current limit x Kt x gear; seed 001 §6.4)", gt=0, le=100)
    com_height: Num = field(0.23, "m", "COM height above the ground while walking", gt=0, le=1)
    step_s: Num = field(0.4, "s", "duration of one step (double + single support)", gt=0.1, le=5)
    double_support_fraction: Num = field(0.05, "-", "double-support share of a step", ge=0.05, lt=0.9)
    step_width: Num = field(0.10, "m", "lateral distance between the feet", gt=0, le=0.5)
    step_height: Num = field(0.02, "m", "swing apex above the ground", ge=0, le=0.2)
    walk_start_s: Num = field(0.5, "s", "first step's double support begins", ge=0)
    preview_s: Num = field(1.6, "s", "ZMP preview horizon (Kajita 2003)", gt=0, le=5)
    preview_r: Num = field(1e-8, "-", "jerk weight R of the preview cost (ZMP error weight Q = 1)", gt=0)
    zmp_outward: Num = field(
        0.015, "m", "single-support ZMP reference this far outside the foot centre (the joints' compliance "
        "shortens the real sway: 15 mm keeps the measured ZMP off the outer sole edge)", ge=-0.05, le=0.05)
    capture_gain: Num = field(0.3, "-", "capture-point feedback: ZMP ref += k (ξ_meas − ξ_ref)", ge=0, le=10)
    ankle_gain: Num = field(0.0, "rad/(m*s)", "ankle strategy: stance ankle rate per metre of ZMP error", ge=0, le=1000)
    ankle_leak_s: Num = field(0.05, "s", "ankle strategy: time constant of the offsets' return to zero", gt=0, le=100)

    @model_validator(mode="after")
    def _reach(self):
        check_lengths("biped.torso_size", self.torso_size)
        if self.com_height >= self.thigh_length + self.shank_length + self.ankle_height + self.hip_offset_z:
            raise ValueError("biped.com_height must be below the straight-leg height (thigh + shank + ankle + hip offset)")
        return self
