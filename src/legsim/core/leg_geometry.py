"""Kinematic description of the four 3-DOF legs, shared by the robot builder and the task layer."""

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class LegGeometry:
    """Leg kinematics in the trunk frame (x forward, y left, z up).

    hip_pos_b: (4, 3) abad axis origins in the trunk frame [m]
    side: (4,) +1 for left legs, -1 for right legs
    abad_offset: lateral distance from the abad axis to the leg's plane (hip pitch axis, knee and
        foot centre), outwards [m]: one for all legs, or (4,) per leg (an imported file's legs
        may differ by a few mm)
    thigh_length, shank_length: hip-to-knee and knee-to-foot-centre lengths [m]
    foot_radius: spherical foot radius [m]
    q_lower, q_upper: (4, 3) joint limits (abad, hip, knee) [rad]

    Legs of another layout (an imported robot whose legs are not abad-hip-knee legs) also carry
    their chain at q = 0, trunk frame: chain_anchor_b, chain_axis_b (4, 3, 3) joint anchors [m]
    and unit axes, chain_foot_b (4, 3) foot centres [m]; FK, Jacobian and IK then use it
    (task/chain_ik.py), warm-started from chain_q_last (4, 3) [rad], the last solution per leg.
    The scalar lengths above are then the distances at q = 0 (for foot placement and reach).
    """

    hip_pos_b: np.ndarray
    side: np.ndarray
    abad_offset: float | np.ndarray
    thigh_length: float
    shank_length: float
    foot_radius: float
    q_lower: np.ndarray
    q_upper: np.ndarray
    chain_anchor_b: np.ndarray | None = None
    chain_axis_b: np.ndarray | None = None
    chain_foot_b: np.ndarray | None = None
    chain_q_last: np.ndarray = field(default_factory=lambda: np.tile([0.0, 0.7, -1.4], (4, 1)))

    @property
    def analytic(self) -> bool:
        """True for abad-hip-knee legs (the closed forms of task/quadruped/kinematics.py apply)."""
        return self.chain_anchor_b is None
