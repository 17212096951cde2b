"""Joint layout of the biped: legs L, R; per leg hip yaw (z), hip roll (x), hip pitch (y), knee
pitch (y), ankle pitch (y), ankle roll (x). Per-leg arrays have shape (2, 6); joint vectors (12,)
are leg-major, left first. Each foot carries four contact points (sole corners: front-left,
front-right, rear-left, rear-right), (8,) in foot-major order.
"""

import numpy as np

BIPED_LEGS = ("L", "R")
BIPED_JOINT_KINDS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
BIPED_JOINT_NAMES = tuple(f"{leg}_{kind}" for leg in BIPED_LEGS for kind in BIPED_JOINT_KINDS)
BIPED_JOINT_AXES = {"hip_yaw": 2, "hip_roll": 0, "hip_pitch": 1, "knee": 1, "ankle_pitch": 1, "ankle_roll": 0}
CORNERS = ("FL", "FR", "RL", "RR")
BIPED_SIDE = np.array([1.0, -1.0])  # +1 left (+y), -1 right
POINTS_PER_FOOT = len(CORNERS)
