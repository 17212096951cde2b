"""Swing-foot trajectory: a cycloid from lift-off to touch-down with a step height.

With progress s ∈ [0, 1] over a swing of duration T and end velocity v_end (the velocity the foot
must have at both ends in the planning frame, e.g. -v_body so that it is at rest on the ground):

    c(s) = s - sin(2πs)/(2π)                 (c(0)=0, c(1)=1, c'(0)=c'(1)=0)
    p(s) = p0 + (p1 - p0)·c(s) + v_end·T·(s - c(s)) + ẑ·h·(1 - cos 2πs)/2

so p(0) = p0, p(1) = p1, ṗ(0) = ṗ(1) = v_end, and the apex is h above the chord at s = 1/2.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def swing_point(p0, p1, s, height, v_end, duration):
    """Swing foot position (3,) [m]: p0, p1 (3,) lift-off and touch-down points [m]; s progress
    [-]; height: apex above the chord [m]; v_end (3,) end velocity [m/s]; duration T [s]."""
    angle = 2 * np.pi * s
    c = s - np.sin(angle) / (2 * np.pi)
    out = p0 + (p1 - p0) * c + v_end * duration * (s - c)
    out[2] += height * (1.0 - np.cos(angle)) / 2.0
    return out


@njit(cache=True)
def swing_velocity(p0, p1, s, height, v_end, duration):
    """Time derivative of :func:`swing_point` (ds/dt = 1/T), (3,) [m/s]."""
    angle = 2 * np.pi * s
    dc = 1.0 - np.cos(angle)  # dc/ds
    out = (p1 - p0) * dc / duration + v_end * (1.0 - dc)
    out[2] += height * np.pi * np.sin(angle) / duration
    return out
