"""``robot``: the parametric quadruped (trunk, legs, masses, joint ranges, gear) and which robot a run simulates."""


from pydantic import model_validator

from legsim.core.config.base import (
    MIN_LENGTH_M,
    MIN_MASS_KG,
    Bool,
    Num,
    Range,
    Section,
    check_lengths,
    check_path,
    check_range,
    field,
)


class RobotConfig(Section):
    source: str = field("builtin:quadruped", "-", "robot: builtin:<name> (legsim robots) or a .urdf/.xml path")
    fixed_base: Bool = field(
        False, "-", "trunk welded to the world 0.5 m up (a bench rig: hanging legs); false: a free trunk"
    )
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
