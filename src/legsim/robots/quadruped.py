"""The built-in parametric 12-DOF quadruped: geometry and mass properties from the config.

Frames: trunk x forward, y left, z up. Each leg hangs from its abad axis (about x) at
``hip_pos_b``; the hip pitch axis (about y) sits ``abad_offset`` further out; thigh and shank
hang down (-z) at zero joint angles. Positive hip angle swings the foot backwards, knee angles
are negative (knee bent backwards, as on Unitree/Mini Cheetah-style robots).
"""

from dataclasses import dataclass

import numpy as np

from legsim.core.config.robot import RobotConfig
from legsim.core.layout import LEG_FRONT, LEG_SIDE, N_LEGS
from legsim.core.leg_geometry import LegGeometry
from legsim.robots.inertia import box_inertia, cylinder_inertia


@dataclass(frozen=True)
class LinkMass:
    """A rigid link: mass [kg], centre of mass in the link frame (3,) [m], principal moments (3,)
    [kg·m²] about the centre of mass, axes aligned with the link frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class QuadrupedDescription:
    """Everything the physics builder and the task layer need to know about the robot."""

    legs: LegGeometry
    body_size: np.ndarray  # (3,) trunk box edge lengths [m]
    trunk: LinkMass
    abad_link: LinkMass  # per leg; com given for a left leg (mirrored in y on the right)
    thigh: LinkMass
    shank: LinkMass
    link_radius: np.ndarray  # (3,) abad cylinder, thigh and shank capsule radii [m]
    rotor_inertia: float  # [kg·m²], reflected as rotor_inertia * gear_ratio² at the joint
    gear_ratio: float

    @property
    def total_mass(self) -> float:
        """Trunk plus four legs [kg]."""
        leg = self.abad_link.mass + self.thigh.mass + self.shank.mass
        return self.trunk.mass + N_LEGS * leg

    @property
    def armature(self) -> float:
        """Reflected rotor inertia at each joint, I_rotor·N² [kg·m²]."""
        return self.rotor_inertia * self.gear_ratio**2


def describe_quadruped(cfg: RobotConfig) -> QuadrupedDescription:
    """Geometry and mass properties of the parametric quadruped from its config table."""
    hip_pos_b = np.stack([LEG_FRONT * cfg.hip_offset_x, LEG_SIDE * cfg.hip_offset_y, np.zeros(N_LEGS)], axis=1)
    lower = np.array([cfg.abad_range_rad[0], cfg.hip_range_rad[0], cfg.knee_range_rad[0]])
    upper = np.array([cfg.abad_range_rad[1], cfg.hip_range_rad[1], cfg.knee_range_rad[1]])
    legs = LegGeometry(
        hip_pos_b=hip_pos_b,
        side=LEG_SIDE.copy(),
        abad_offset=cfg.abad_link_length,
        thigh_length=cfg.thigh_length,
        shank_length=cfg.shank_length,
        foot_radius=cfg.foot_radius,
        q_lower=np.tile(lower, (N_LEGS, 1)),
        q_upper=np.tile(upper, (N_LEGS, 1)),
    )
    size = np.array(cfg.body_size, dtype=float)
    return QuadrupedDescription(
        legs=legs,
        body_size=size,
        trunk=LinkMass(cfg.body_mass, np.zeros(3), box_inertia(cfg.body_mass, size)),
        abad_link=LinkMass(
            cfg.abad_link_mass,
            np.array([0.0, cfg.abad_link_length / 2, 0.0]),
            cylinder_inertia(cfg.abad_link_mass, cfg.abad_link_radius, cfg.abad_link_length, axis=1),
        ),
        thigh=_hanging_link(cfg.thigh_mass, cfg.thigh_radius, cfg.thigh_length),
        shank=_hanging_link(cfg.shank_mass, cfg.shank_radius, cfg.shank_length),
        link_radius=np.array([cfg.abad_link_radius, cfg.thigh_radius, cfg.shank_radius]),
        rotor_inertia=cfg.rotor_inertia,
        gear_ratio=cfg.gear_ratio,
    )


def _hanging_link(mass: float, radius: float, length: float) -> LinkMass:
    """A uniform cylinder hanging from its joint along -z."""
    return LinkMass(mass, np.array([0.0, 0.0, -length / 2]), cylinder_inertia(mass, radius, length, axis=2))
