"""Kinematic geometry of the biped's legs, shared by the builder (robots/) and the task layer.

Per leg (core/layout.py's BIPED: L, R): hip yaw (z), hip roll (x), hip pitch (y), knee pitch (y),
ankle pitch (y), ankle roll (x); per-leg arrays have shape (2, 6). Each sole carries four contact
points at its corners (front-left, front-right, rear-left, rear-right).
"""

from dataclasses import dataclass

import numpy as np

BIPED_JOINT_AXES = {"hip_yaw": 2, "hip_roll": 0, "hip_pitch": 1, "knee": 1, "ankle_pitch": 1, "ankle_roll": 0}
CORNERS = ("FL", "FR", "RL", "RR")
BIPED_SIDE = np.array([1.0, -1.0])  # +1 left (+y), -1 right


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
