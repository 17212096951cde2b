"""Static stability on the ground plane: the support polygon of the feet in contact, the margin of
the centre of mass's ground projection against it, and the zero-moment point.

- Support polygon: the convex hull of the contacting feet's (x, y) [m] (Andrew's monotone chain,
  which also takes the degenerate one- and two-foot supports that Qhull refuses).
- Margin: the signed distance of a point to that hull [m], positive inside (distance to the nearest
  edge), negative outside (minus the distance to the hull).
- Stable: margin ≥ −STABLE_TOLERANCE_M. A line support (the two diagonal feet of a trot) has no
  interior, so a COM projection within the tolerance of the line counts as on it.
- ZMP: on level ground the zero-moment point is the centre of pressure of the vertical contact
  forces, p = Σ F_z,i p_i / Σ F_z,i (Sardain & Bessonnet 2004); undefined (NaN) when the feet
  carry less than MIN_LOAD_N.
"""

import numpy as np

STABLE_TOLERANCE_M = 0.02  # [m] how far outside the support polygon still counts as on it
MIN_LOAD_N = 1.0  # [N] total vertical foot force below which there is no centre of pressure


def convex_hull(points: np.ndarray) -> np.ndarray:
    """points: (k, 2) [m] -> (h, 2) hull vertices counter-clockwise, h ≤ k (collinear points
    dropped; one point or two distinct points come back as they are)."""
    pts = np.unique(np.asarray(points, dtype=float), axis=0)  # sorted by x, then y
    if len(pts) <= 2:
        return pts

    def chain(sequence):
        out: list[np.ndarray] = []
        for p in sequence:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0.0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """z of (a − o) × (b − o): > 0 when o → a → b turns left."""
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def margin(point: np.ndarray, hull: np.ndarray) -> float:
    """Signed distance [m] of ``point`` (2,) to the convex polygon ``hull`` (h, 2), CCW: positive
    inside, negative outside; −inf without any vertex."""
    if len(hull) == 0:
        return -np.inf
    if len(hull) == 1:
        return -float(np.linalg.norm(point - hull[0]))
    starts, ends = hull, np.roll(hull, -1, axis=0)
    edges = ends - starts
    rel = point - starts
    along = np.clip(np.einsum("ij,ij->i", rel, edges) / np.einsum("ij,ij->i", edges, edges), 0.0, 1.0)
    nearest = float(np.min(np.linalg.norm(rel - along[:, None] * edges, axis=1)))
    inside = len(hull) >= 3 and bool(np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] >= 0.0))
    return nearest if inside else -nearest


def centre_of_pressure(foot_xy: np.ndarray, force_z: np.ndarray) -> np.ndarray:
    """foot_xy: (4, 2) [m], force_z: (4,) vertical foot forces [N] -> (2,) centre of pressure [m]
    of the pushing feet (F_z > 0), NaN when they carry less than MIN_LOAD_N."""
    load = np.maximum(force_z, 0.0)
    total = float(load.sum())
    if total < MIN_LOAD_N:
        return np.full(2, np.nan)
    return load @ foot_xy / total


def support_series(
    foot_xy: np.ndarray, in_contact: np.ndarray, force_z: np.ndarray, com_xy: np.ndarray
) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Per sample n: foot_xy (n, 4, 2) [m], in_contact (n, 4) bool, force_z (n, 4) [N], com_xy
    (n, 2) [m] -> (support hull (h_i, 2) per sample, margin (n,) [m] of the COM projection,
    ZMP (n, 2) [m])."""
    hulls = [convex_hull(feet[contact]) for feet, contact in zip(foot_xy, in_contact)]
    margins = np.array([margin(c, h) for c, h in zip(com_xy, hulls)])
    zmp = np.array([centre_of_pressure(f, fz) for f, fz in zip(foot_xy, force_z)]).reshape(-1, 2)
    return hulls, margins, zmp


def is_stable(margin_m: np.ndarray) -> np.ndarray:
    """The stability indicator: margin [m] ≥ −STABLE_TOLERANCE_M (NaN counts as unstable)."""
    return np.nan_to_num(np.asarray(margin_m, dtype=float), nan=-np.inf) >= -STABLE_TOLERANCE_M
