"""Biped swing-foot trajectory with zero velocity at lift-off and touch-down.

Progress s = (t − t_lift)/T ∈ [0, 1]; horizontal motion along the quintic smoothstep
c(s) = 10s³ − 15s⁴ + 6s⁵ (c' = c'' = 0 at both ends), height a raised cosine h(1 − cos 2πs)/2
(zero vertical velocity at both ends), on top of the straight line between the two footholds:

    p(s) = p0 + (p1 − p0)·c(s) + ẑ·h·(1 − cos 2πs)/2
"""

import numpy as np


def swing_position(p0: np.ndarray, p1: np.ndarray, s: float, height_m: float) -> np.ndarray:
    """Foot position (3,) [m] between lift-off p0 (3,) and touch-down p1 (3,) at progress s."""
    s = min(max(s, 0.0), 1.0)
    c = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    out = p0 + (p1 - p0) * c
    out[2] += height_m * (1.0 - np.cos(2.0 * np.pi * s)) / 2.0
    return out


def swing_velocity(p0: np.ndarray, p1: np.ndarray, s: float, height_m: float, duration_s: float) -> np.ndarray:
    """d/dt of :func:`swing_position` (3,) [m/s] for a swing lasting duration_s [s]."""
    s = min(max(s, 0.0), 1.0)
    dc = 30.0 * s * s * (1.0 - s) ** 2
    out = (p1 - p0) * dc / duration_s
    out[2] += height_m * np.pi * np.sin(2.0 * np.pi * s) / duration_s
    return out
