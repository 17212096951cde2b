"""The built-in parametric 12-DOF biped (Nao-class): geometry and mass properties from ``biped.*``.

Frames: torso x forward, y left, z up; the torso frame origin is ``hip_offset_z`` above the hip
joint centres, the torso box's centre ``TORSO_BOX_LIFT`` above the origin and its CG
``torso_com_offset_z`` from the box centre (seed 001 §3.1: measured CG, not the CAD one). Each leg
(layout: core/biped_layout.py) has its three hip axes and its two ankle axes meeting in one point;
at q = 0 the leg hangs straight down. Positive pitch angles rotate about +y (a positive knee bends
the knee forwards, the foot backwards).
"""

from dataclasses import dataclass

import numpy as np

from legsim.core.biped_geometry import BipedLegGeometry
from legsim.core.biped_geometry import BIPED_SIDE
from legsim.core.config.biped import BipedConfig
from legsim.robots.inertia import box_inertia, cylinder_inertia
from legsim.robots.quadruped import LinkMass

TORSO_BOX_LIFT = 0.05  # [m] torso box centre above the torso frame origin
HIP_LINK_SIZE = np.array([0.04, 0.04, 0.04])  # [m] hip yaw/roll link boxes
ANKLE_LINK_SHARE = 0.45  # of biped.foot_mass in the ankle-pitch link, the rest in the foot
# Nao-class joint ranges per leg [rad]: hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll
Q_LOWER = np.array([-1.145, -0.379, -1.535, -0.092, -1.189, -0.397])
Q_UPPER = np.array([0.740, 0.790, 0.484, 2.112, 0.922, 0.769])


@dataclass(frozen=True)
class BipedDescription:
    """Everything the physics builder and the task layer need to know about the biped."""

    legs: BipedLegGeometry
    torso_size: np.ndarray  # (3,) [m]
    torso: LinkMass
    hip_yaw_link: LinkMass
    hip_roll_link: LinkMass
    thigh: LinkMass
    shank: LinkMass
    ankle_link: LinkMass
    foot: LinkMass
    link_radius: float
    contact_radius: float
    armature: float  # reflected rotor inertia I_rotor·N² [kg·m²]

    @property
    def total_mass(self) -> float:
        leg = sum(link.mass for link in (self.hip_yaw_link, self.hip_roll_link, self.thigh, self.shank, self.ankle_link, self.foot))
        return self.torso.mass + 2 * leg

    def sole_corners(self) -> np.ndarray:
        """(4, 3) contact-point centres in the foot frame (ankle joint centre) [m]: FL, FR, RL, RR."""
        g = self.legs
        x, y, z = g.foot_length / 2, g.foot_width / 2, -g.ankle_height + self.contact_radius
        return np.array([[x, y, z], [x, -y, z], [-x, y, z], [-x, -y, z]])


def describe_biped(cfg: BipedConfig) -> BipedDescription:
    """The biped of a ``biped`` config table."""
    legs = BipedLegGeometry(
        hip_pos_b=np.stack([np.zeros(2), BIPED_SIDE * cfg.hip_offset_y, np.full(2, -cfg.hip_offset_z)], axis=1),
        thigh_length=cfg.thigh_length, shank_length=cfg.shank_length, ankle_height=cfg.ankle_height,
        foot_length=cfg.foot_length, foot_width=cfg.foot_width,
        q_lower=np.tile(Q_LOWER, (2, 1)), q_upper=np.tile(Q_UPPER, (2, 1)),
    )
    size = np.array(cfg.torso_size, dtype=float)
    half_hip = cfg.hip_link_mass / 2
    ankle_mass = ANKLE_LINK_SHARE * cfg.foot_mass
    foot_mass = cfg.foot_mass - ankle_mass
    sole = np.array([cfg.foot_length, cfg.foot_width, 0.02])
    thigh = _hanging(cfg.thigh_mass, cfg.link_radius, cfg.thigh_length)
    return BipedDescription(
        legs=legs,
        torso_size=size,
        torso=LinkMass(cfg.torso_mass, np.array([0.0, 0.0, TORSO_BOX_LIFT + cfg.torso_com_offset_z]),
                       box_inertia(cfg.torso_mass, size)),
        hip_yaw_link=LinkMass(half_hip, np.zeros(3), box_inertia(half_hip, HIP_LINK_SIZE)),
        hip_roll_link=LinkMass(half_hip, np.zeros(3), box_inertia(half_hip, HIP_LINK_SIZE)),
        thigh=LinkMass(thigh.mass, thigh.com, thigh.inertia * cfg.thigh_inertia_scale),
        shank=_hanging(cfg.shank_mass, cfg.link_radius, cfg.shank_length),
        ankle_link=LinkMass(ankle_mass, np.zeros(3), box_inertia(ankle_mass, HIP_LINK_SIZE)),
        foot=LinkMass(foot_mass, np.array([0.0, 0.0, -cfg.ankle_height + 0.01]), box_inertia(foot_mass, sole)),
        link_radius=cfg.link_radius,
        contact_radius=cfg.contact_radius,
        armature=cfg.rotor_inertia * cfg.gear_ratio**2,
    )


def _hanging(mass: float, radius: float, length: float) -> LinkMass:
    """A uniform cylinder hanging from its joint along −z."""
    return LinkMass(mass, np.array([0.0, 0.0, -length / 2]), cylinder_inertia(mass, radius, length, axis=2))
