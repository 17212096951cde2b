"""Leg and joint layout shared by every layer.

Legs are ordered FL, FR, RL, RR; each leg has abad, hip, knee joints. Per-leg arrays have shape
(4, 3) and flattened joint vectors (12,) follow the same order (leg-major).
"""

import numpy as np

LEGS = ("FL", "FR", "RL", "RR")
JOINT_KINDS = ("abad", "hip", "knee")
N_LEGS = len(LEGS)
JOINT_NAMES = tuple(f"{leg}_{kind}" for leg in LEGS for kind in JOINT_KINDS)

# +1 for legs on the left (+y) side, -1 for the right side: (4,)
LEG_SIDE = np.array([1.0, -1.0, 1.0, -1.0])
# +1 for front legs (+x), -1 for rear legs: (4,)
LEG_FRONT = np.array([1.0, 1.0, -1.0, -1.0])
# Trot: diagonal pairs (FL, RR) and (FR, RL) half a cycle apart: (4,) phase offsets [cycles]
TROT_PHASE_OFFSET = np.array([0.0, 0.5, 0.5, 0.0])


def per_joint_kind(values) -> np.ndarray:
    """Expand a scalar or a (3,) per-kind value (abad, hip, knee) to a (12,) joint vector."""
    arr = np.broadcast_to(np.asarray(values, dtype=float), (len(JOINT_KINDS),))
    return np.tile(arr, N_LEGS)
