"""Kinematic description of the four 3-DOF legs, shared by the robot builder and the task layer."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LegGeometry:
    """Leg kinematics in the trunk frame (x forward, y left, z up).

    hip_pos_b: (4, 3) abad axis origins in the trunk frame [m]
    side: (4,) +1 for left legs, -1 for right legs
    abad_offset: lateral distance from the abad axis to the hip pitch axis [m]
    thigh_length, shank_length: hip-to-knee and knee-to-foot-centre lengths [m]
    foot_radius: spherical foot radius [m]
    q_lower, q_upper: (4, 3) joint limits (abad, hip, knee) [rad]
    """

    hip_pos_b: np.ndarray
    side: np.ndarray
    abad_offset: float
    thigh_length: float
    shank_length: float
    foot_radius: float
    q_lower: np.ndarray
    q_upper: np.ndarray
