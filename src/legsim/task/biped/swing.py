"""Biped swing-foot trajectory with zero velocity at lift-off and touch-down.

Progress s = (t − t_lift)/T ∈ [0, 1]; horizontal motion along the quintic smoothstep
c(s) = 10s³ − 15s⁴ + 6s⁵ (c' = c'' = 0 at both ends), height a raised cosine h(1 − cos 2πs)/2
(zero vertical velocity at both ends), on top of the straight line between the two footholds:

    p(s) = p0 + (p1 − p0)·c(s) + ẑ·h·(1 − cos 2πs)/2
"""

import numpy as np
from numba import njit


@njit(cache=True)
def swing_position(p0, p1, s, height_m, out):
    """Foot position into out (3,) [m] between lift-off p0 (3,) and touch-down p1 (3,) [m] at
    progress s (clipped to [0, 1]) with apex height height_m [m]; out may be p0."""
    s = min(max(s, 0.0), 1.0)
    c = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    lift = height_m * (1.0 - np.cos(2.0 * np.pi * s)) / 2.0
    for a in range(3):
        out[a] = p0[a] + (p1[a] - p0[a]) * c
    out[2] += lift
