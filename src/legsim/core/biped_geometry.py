"""Kinematic geometry of the biped's legs, shared by the builder (robots/) and the task layer."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BipedLegGeometry:
    """hip_pos_b (2, 3): where the three hip axes (yaw z, roll x, pitch y) meet, torso frame [m];
    thigh_length A and shank_length B [m] (hip -> knee -> ankle, along −z at q = 0); ankle_height
    [m]: sole below the point where the ankle pitch and roll axes meet; foot_length, foot_width
    [m]: the rectangular sole, centred under the ankle; q_lower, q_upper (2, 6) joint ranges [rad]."""

    hip_pos_b: np.ndarray
    thigh_length: float
    shank_length: float
    ankle_height: float
    foot_length: float
    foot_width: float
    q_lower: np.ndarray
    q_upper: np.ndarray
