"""Swing-foot trajectory: a cycloid from lift-off to touch-down with a step height.

With progress s ∈ [0, 1] over a swing of duration T and end velocity v_end (the velocity the foot
must have at both ends in the planning frame, e.g. -v_body so that it is at rest on the ground):

    c(s) = s - sin(2πs)/(2π)                 (c(0)=0, c(1)=1, c'(0)=c'(1)=0)
    p(s) = p0 + (p1 - p0)·c(s) + v_end·T·(s - c(s)) + ẑ·h·(1 - cos 2πs)/2

so p(0) = p0, p(1) = p1, ṗ(0) = ṗ(1) = v_end. Horizontally that is all; vertically the height
change Δz = z1 - z0 is not spread over the whole swing but made in one half of it, the first half
stepping up and the second stepping down:

    z(s) = z0 + Δz·c(u) + v_end,z·T·(s - c(s)) + h·(1 - cos 2πs)/2,
    u = clip(2s, 0, 1) if Δz > 0 else clip(2s - 1, 0, 1)

so the apex (s = 1/2) is h above the higher end, and a foot stepping onto a stair is already at
the stair's height when its horizontal travel is half done: a chord spread over the whole swing
brushes a riser that lies near either end of the step.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def _cycloid(s):
    """c(s) = s - sin(2πs)/(2π) and its derivative dc/ds = 1 - cos(2πs)."""
    angle = 2 * np.pi * s
    return s - np.sin(angle) / (2 * np.pi), 1.0 - np.cos(angle)


@njit(cache=True)
def _height_change_progress(s, rise):
    """(u, du/ds): the half of the swing in which a rise > 0 (first half) or a drop (second) is made."""
    u = 2.0 * s if rise > 0.0 else 2.0 * s - 1.0
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0
    return u, 2.0


@njit(cache=True)
def swing_point(p0, p1, s, height, v_end, duration):
    """Swing foot position (3,) [m]: p0, p1 (3,) lift-off and touch-down points [m]; s progress
    [-]; height: apex above the higher end [m]; v_end (3,) end velocity [m/s]; duration T [s]."""
    c, _ = _cycloid(s)
    out = p0 + (p1 - p0) * c + v_end * duration * (s - c)
    rise = p1[2] - p0[2]
    u, _ = _height_change_progress(s, rise)
    c_rise, _ = _cycloid(u)
    out[2] += rise * (c_rise - c) + height * (1.0 - np.cos(2 * np.pi * s)) / 2.0
    return out


@njit(cache=True)
def swing_velocity(p0, p1, s, height, v_end, duration):
    """Time derivative of :func:`swing_point` (ds/dt = 1/T), (3,) [m/s]."""
    _, dc = _cycloid(s)
    out = (p1 - p0) * dc / duration + v_end * (1.0 - dc)
    rise = p1[2] - p0[2]
    u, du = _height_change_progress(s, rise)
    _, dc_rise = _cycloid(u)
    out[2] += rise * (dc_rise * du - dc) / duration + height * np.pi * np.sin(2 * np.pi * s) / duration
    return out
