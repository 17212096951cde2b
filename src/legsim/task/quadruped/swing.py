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


# -- the swing profile families (gait.swing_profile) ----------------------------------------------
# Each gives a timing c(s) (c(0) = 0, c(1) = 1, c'(0) = c'(1) = 0) for the horizontal travel and a
# lift b(s) (b(0) = b(1) = 0, b(1/2) = 1) scaled by the step height, in the cycloid's form
#     p(s) = p0 + (p1 - p0)·c(s) + v_end·T·(s - c(s)),  z += Δz·(c(u) - c(s)) + h·b(s)
# so every profile starts and ends on its points with the end velocity and makes a stair's height
# change in the half of the swing that clears the riser. The ellipse instead tilts its major axis
# along the chord (seed 000 §3.3.2: z = b·sinθ + x·tanα), the apex h above the chord's midpoint.
PROFILES = ("cycloid", "bezier", "quintic", "spline", "ellipse")
CYCLOID, BEZIER, QUINTIC, SPLINE, ELLIPSE = range(len(PROFILES))

# 12 control points (MIT Cheetah style, Hyun et al. 2014): the foot pulls back a little after lift-off
# and reaches past the touch-down point before settling onto it (x: fraction of the step; symmetric,
# x_k + x_(11-k) = 1), and rises steeply to a flat top (z: fraction of the apex, normalised below).
BEZIER_X = np.array([0.0, 0.0, -0.08, -0.08, -0.08, 0.5, 0.5, 1.08, 1.08, 1.08, 1.0, 1.0])
_BEZIER_Z_RAW = np.array([0.0, 0.0, 0.9, 0.9, 0.9, 1.1, 1.1, 0.9, 0.9, 0.9, 0.0, 0.0])
_BINOMIAL_11 = np.array([1.0, 11.0, 55.0, 165.0, 330.0, 462.0, 462.0, 330.0, 165.0, 55.0, 11.0, 1.0])
BEZIER_Z = _BEZIER_Z_RAW / float(_BINOMIAL_11 @ _BEZIER_Z_RAW / 2.0**11)  # B_z(1/2) = 1

# Spline table (seed 000 §3.3.1: a gait table of points, cubic spline between them): knots in s and
# the timing / lift at each; clamped cubic splines (zero slope at both ends) through them.
SPLINE_S = np.array([0.0, 0.2, 0.5, 0.8, 1.0])
SPLINE_C = np.array([0.0, 0.1, 0.5, 0.9, 1.0])
SPLINE_B = np.array([0.0, 0.7, 1.0, 0.7, 0.0])


def _clamped_spline_coefficients(knots_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(4, k-1) piecewise-cubic coefficients (highest power first) of the clamped spline."""
    from scipy.interpolate import CubicSpline

    return np.ascontiguousarray(CubicSpline(knots_s, values, bc_type="clamped").c)


SPLINE_C_COEF = _clamped_spline_coefficients(SPLINE_S, SPLINE_C)
SPLINE_B_COEF = _clamped_spline_coefficients(SPLINE_S, SPLINE_B)


@njit(cache=True)
def _quintic(s):
    """q(s) = 10s³ - 15s⁴ + 6s⁵: q(0) = 0, q(1) = 1, zero velocity and acceleration at both ends."""
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


@njit(cache=True)
def _bernstein(points, s):
    """The Bézier curve of the control points (12,) at s (de Casteljau)."""
    work = points.copy()
    n = work.shape[0]
    for level in range(1, n):
        for k in range(n - level):
            work[k] = (1.0 - s) * work[k] + s * work[k + 1]
    return work[0]


@njit(cache=True)
def _piecewise_cubic(knots_s, coef, s):
    """The spline of ``coef`` (4, k-1) on knots (k,) at s in [0, 1]."""
    seg = 0
    while seg < knots_s.shape[0] - 2 and s > knots_s[seg + 1]:
        seg += 1
    d = s - knots_s[seg]
    return ((coef[0, seg] * d + coef[1, seg]) * d + coef[2, seg]) * d + coef[3, seg]


@njit(cache=True)
def profile_timing_lift(profile, s):
    """(c(s), b(s)) of one profile (not the ellipse) at progress s ∈ [0, 1]."""
    if profile == BEZIER:
        return _bernstein(BEZIER_X, s), _bernstein(BEZIER_Z, s)
    if profile == QUINTIC:  # the lift: a quintic up in the first half, down in the second (seed 002)
        return _quintic(s), _quintic(2.0 * s) if s <= 0.5 else _quintic(2.0 - 2.0 * s)
    if profile == SPLINE:
        return _piecewise_cubic(SPLINE_S, SPLINE_C_COEF, s), _piecewise_cubic(SPLINE_S, SPLINE_B_COEF, s)
    c, _ = _cycloid(s)
    return c, (1.0 - np.cos(2 * np.pi * s)) / 2.0


@njit(cache=True)
def ellipse_point(p0, p1, s, height, v_end, duration):
    """The slope-corrected half ellipse (seed 000 §3.3.2): θ = π·c(s) (cycloid timing) runs the
    ellipse x = a(1 - cos θ), z = h·sin θ along the chord p0 -> p1 (a = |p1 - p0|/2 horizontally;
    the chord's slope tan α carries z with x), plus the v_end term: apex at s = 1/2, h above the
    chord's midpoint."""
    c, _ = _cycloid(s)
    theta = np.pi * c
    along = (1.0 - np.cos(theta)) / 2.0  # fraction of the chord
    out = p0 + (p1 - p0) * along + v_end * duration * (s - along)
    out[2] += height * np.sin(theta)
    return out


@njit(cache=True)
def profile_point(profile, p0, p1, s, height, v_end, duration):
    """The swing foot position (3,) [m] of ``profile`` (an index into PROFILES); arguments as
    :func:`swing_point` (the cycloid)."""
    if profile == CYCLOID:
        return swing_point(p0, p1, s, height, v_end, duration)
    if profile == ELLIPSE:
        return ellipse_point(p0, p1, s, height, v_end, duration)
    c, lift = profile_timing_lift(profile, s)
    out = p0 + (p1 - p0) * c + v_end * duration * (s - c)
    rise = p1[2] - p0[2]
    u, _ = _height_change_progress(s, rise)
    c_rise, _ = profile_timing_lift(profile, u)
    out[2] += rise * (c_rise - c) + height * lift
    return out
