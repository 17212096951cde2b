"""Balance quantities of a biped from the contact forces: centre of pressure (the measured ZMP),
the support polygon, the ZMP's margin inside it, and the capture point.

    p = Σ_i F_z,i r_i / Σ_i F_z,i          (COP of the contact points r_i, horizontal)
    ξ = x + ẋ / ω,  ω = √(g / z_c)         (capture point / divergent component of motion)

The support polygon is the convex hull of the sole corners of every foot that carries load; the
margin is the signed distance from p to its boundary (> 0 inside). The COP of compressive forces
always lies in the hull of the loaded points, so margin 0 means the foot has rolled onto an edge.
"""

import numpy as np
from numba import njit

from legsim.core.constants import GRAVITY


@njit(cache=True)
def center_of_pressure(points_w, forces_w):
    """points_w, forces_w: (n, 3) contact points [m] and forces on the robot [N], world.
    Returns the COP (2,) [m] of the compressive normal forces (NaN without load) and their sum [N]."""
    total, moment_x, moment_y = 0.0, 0.0, 0.0
    for i in range(points_w.shape[0]):
        fz = max(forces_w[i, 2], 0.0)
        total += fz
        moment_x += fz * points_w[i, 0]
        moment_y += fz * points_w[i, 1]
    cop = np.full(2, np.nan)
    if total > 0.0:
        cop[0], cop[1] = moment_x / total, moment_y / total
    return cop, total


@njit(cache=True)
def capture_point(com_xy: np.ndarray, com_vel_xy: np.ndarray, com_height_m: float) -> np.ndarray:
    """ξ = x + ẋ/ω (2,) [m], ω = √(g/z_c)."""
    return com_xy + com_vel_xy / np.sqrt(GRAVITY / com_height_m)


@njit(cache=True)
def support_margin(points_xy, px, py):
    """Signed distance [m] from (px, py) to the boundary of the convex hull of points_xy (m, 2) [m]:
    > 0 inside, < 0 outside; a support without area (one point, or points on a line: a trot's
    diagonal feet) has no inside: minus the distance to its nearest point or segment; −inf without
    points or for a NaN point. For the few points of a support polygon (m ≤ ~16): every ordered
    pair with all points on its left is a hull edge."""
    m = points_xy.shape[0]
    if m == 0 or not (np.isfinite(px) and np.isfinite(py)):
        return -np.inf
    if m < 3 or not _has_area(points_xy):
        return -_distance_to_segments(points_xy, px, py)
    inside, outside = np.inf, np.inf
    is_inside = True
    for i in range(m):
        for j in range(m):
            if i == j:
                continue
            ex, ey = points_xy[j, 0] - points_xy[i, 0], points_xy[j, 1] - points_xy[i, 1]
            length = np.hypot(ex, ey)
            if length <= 0.0:
                continue
            nx, ny = -ey / length, ex / length  # left normal: the hull lies left of a CCW edge i -> j
            edge = True
            for k in range(m):
                if (points_xy[k, 0] - points_xy[i, 0]) * nx + (points_xy[k, 1] - points_xy[i, 1]) * ny < -1e-12:
                    edge = False
                    break
            if not edge:
                continue
            d = (px - points_xy[i, 0]) * nx + (py - points_xy[i, 1]) * ny
            inside = min(inside, d)
            if d < 0.0:
                is_inside = False
                s = ((px - points_xy[i, 0]) * ex + (py - points_xy[i, 1]) * ey) / (length * length)
                s = min(max(s, 0.0), 1.0)
                outside = min(outside, np.hypot(points_xy[i, 0] + s * ex - px, points_xy[i, 1] + s * ey - py))
    return inside if is_inside else -outside


@njit(cache=True)
def _distance_to_segments(points_xy, px, py):
    """The distance [m] from (px, py) to the nearest point of any segment between two of the points
    (m, 2) (or to the one point)."""
    m = points_xy.shape[0]
    nearest = np.hypot(points_xy[0, 0] - px, points_xy[0, 1] - py)
    for i in range(m):
        for j in range(i, m):
            ex, ey = points_xy[j, 0] - points_xy[i, 0], points_xy[j, 1] - points_xy[i, 1]
            length_sq = ex * ex + ey * ey
            s = 0.0 if length_sq <= 0.0 else ((px - points_xy[i, 0]) * ex + (py - points_xy[i, 1]) * ey) / length_sq
            s = min(max(s, 0.0), 1.0)
            nearest = min(nearest, np.hypot(points_xy[i, 0] + s * ex - px, points_xy[i, 1] + s * ey - py))
    return nearest


@njit(cache=True)
def _has_area(points_xy):
    """True if some three of the points (m, 2) are not on one line."""
    m = points_xy.shape[0]
    for i in range(m):
        for j in range(i + 1, m):
            for k in range(j + 1, m):
                ax, ay = points_xy[j, 0] - points_xy[i, 0], points_xy[j, 1] - points_xy[i, 1]
                bx, by = points_xy[k, 0] - points_xy[i, 0], points_xy[k, 1] - points_xy[i, 1]
                if abs(ax * by - ay * bx) > 1e-12:
                    return True
    return False
