"""Swing-foot trajectory: a cycloid from lift-off to touch-down with a step height.

With progress s ∈ [0, 1] over a swing of duration T and end velocity v_end (the velocity the foot
must have at both ends in the planning frame, e.g. -v_body so that it is at rest on the ground):

    c(s) = s - sin(2πs)/(2π)                 (c(0)=0, c(1)=1, c'(0)=c'(1)=0)
    p(s) = p0 + (p1 - p0)·c(s) + v_end·T·(s - c(s)) + ẑ·h·(1 - cos 2πs)/2

so p(0) = p0, p(1) = p1, ṗ(0) = ṗ(1) = v_end, and the apex is h above the chord at s = 1/2.
"""

import numpy as np
from numba import njit


def cycloid(s: np.ndarray) -> np.ndarray:
    """Normalised cycloid c(s) = s - sin(2πs)/(2π), s: (...,) in [0, 1]."""
    return s - np.sin(2 * np.pi * s) / (2 * np.pi)


def swing_position(p0, p1, s, height, v_end, duration) -> np.ndarray:
    """Swing foot positions.

    p0, p1: (n, 3) lift-off and touch-down points [m]; s: (n,) progress [-]; height: apex
    height above the chord [m]; v_end: (3,) end velocity [m/s]; duration: swing time T [s].
    Returns (n, 3) [m].
    """
    return _swing(_f(p0), _f(p1), _f(s), float(height), _f(v_end), float(duration), False)


def swing_velocity(p0, p1, s, height, v_end, duration) -> np.ndarray:
    """Time derivative of :func:`swing_position` (ds/dt = 1/T), (n, 3) [m/s]."""
    return _swing(_f(p0), _f(p1), _f(s), float(height), _f(v_end), float(duration), True)


def _f(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


@njit(cache=True)
def _swing(p0, p1, s, height, v_end, duration, derivative):
    out = np.empty_like(p0)
    for i in range(p0.shape[0]):
        if derivative:
            angle = 2 * np.pi * s[i]
            dc = 1.0 - np.cos(angle)  # dc/ds
            out[i] = ((p1[i] - p0[i]) * dc) / duration + v_end * (1.0 - dc)
            out[i, 2] += height * np.pi * np.sin(angle) / duration
        else:
            out[i] = swing_point(p0[i], p1[i], s[i], height, v_end, duration)
    return out


@njit(cache=True)
def swing_point(p0, p1, s, height, v_end, duration):
    """One foot of :func:`swing_position`: p0, p1, v_end (3,); s, height, duration scalars."""
    angle = 2 * np.pi * s
    c = s - np.sin(angle) / (2 * np.pi)
    out = p0 + (p1 - p0) * c + v_end * duration * (s - c)
    out[2] += height * (1.0 - np.cos(angle)) / 2.0
    return out
