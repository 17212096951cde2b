"""Analytic forward and inverse kinematics of the 3-DOF abad-hip-knee leg, vectorised over legs.

Foot centre relative to the leg's abad axis origin, trunk frame (geometry in LegGeometry):

    sagittal (abad frame):  x = -l1 sin(θh) - l2 sin(θh + θk),   z = -l1 cos(θh) - l2 cos(θh + θk)
    lateral offset:          y0 = side · l_abad
    trunk frame:             p = R_x(θa) · (x, y0, z)

Inverse: the leg's length in its sagittal plane L = sqrt(py² + pz² - y0²), then
θa = atan2(pz, py) - atan2(-L, y0), θk = -acos((D² - l1² - l2²) / (2 l1 l2)) with D² = x² + L²,
θh = atan2(-x, L) - atan2(l2 sin θk, l1 + l2 cos θk). This is the walking branch: foot below the
hip pitch axis in the leg plane (z' = -L < 0), knee bent backwards. Targets the leg cannot reach
are clamped to the reachable shell (radius between the knee-limited minimum and maximum) along
the same direction from the hip pitch axis, so the result never contains NaN.

Legs of another layout (LegGeometry.analytic False) go through the numeric chain of
task/chain_ik.py instead, with the same signatures.
"""

import numpy as np
from numba import njit

from legsim.core.leg_geometry import LegGeometry
from legsim.task import chain_ik

REACH_MARGIN = 1e-9  # keeps acos strictly inside its domain [m]
MIN_LEG_PLANE_SQ = 1e-18  # smallest squared leg length in the abad plane [m²] (REACH_MARGIN²)


def leg_fk(q: np.ndarray, geo: LegGeometry) -> np.ndarray:
    """q: (4, 3) joint angles (abad, hip, knee) [rad] -> (4, 3) foot centres relative to the
    abad axis origins, trunk frame [m]."""
    q = np.asarray(q, dtype=float)
    if not geo.analytic:
        return np.stack([chain_ik.chain_fk(_chain(geo, i), q[i])[0] for i in range(len(q))]) - geo.hip_pos_b
    return _leg_fk(q, geo.side * geo.abad_offset, geo.thigh_length, geo.shank_length)


def _chain(geo: LegGeometry, leg: int) -> chain_ik.LegChain:
    """The numeric-IK chain of one leg of a non-analytic geometry."""
    return chain_ik.LegChain(geo.chain_anchor_b[leg], geo.chain_axis_b[leg], geo.chain_foot_b[leg],
                             geo.q_lower[leg], geo.q_upper[leg])


def _chain_ik(p: np.ndarray, geo: LegGeometry) -> tuple[np.ndarray, np.ndarray]:
    """leg_ik for a non-analytic geometry: rows r of p (relative to the hips) solved on leg r % 4,
    each warm-started from that leg's last solution."""
    n = len(geo.side)
    q, reachable = np.empty_like(p), np.empty(len(p), dtype=bool)
    for r in range(len(p)):
        leg = r % n
        q[r], reachable[r], _ = chain_ik.chain_ik(_chain(geo, leg), p[r] + geo.hip_pos_b[leg], geo.chain_q_last[leg])
        geo.chain_q_last[leg] = q[r]
    return q, reachable


@njit(cache=True)
def _leg_fk(q, y0, l1, l2):
    abad, hip, knee = q[:, 0], q[:, 1], q[:, 2]
    x = -l1 * np.sin(hip) - l2 * np.sin(hip + knee)
    z = -l1 * np.cos(hip) - l2 * np.cos(hip + knee)
    c, s = np.cos(abad), np.sin(abad)
    out = np.empty_like(q)
    out[:, 0], out[:, 1], out[:, 2] = x, c * y0 - s * z, s * y0 + c * z
    return out


def reach_limits(geo: LegGeometry) -> tuple[np.ndarray, np.ndarray]:
    """(4,) minimum and maximum hip-pitch-axis-to-foot distance allowed by the knee range [m]:
    D² = l1² + l2² + 2 l1 l2 cos θk at the most bent and the straightest knee the range allows.
    A knee bends at most π (folded: D = |l1 − l2|), an unlimited knee reaches both ends and a
    range that holds 0 reaches straight (D = l1 + l2), so the limits are always finite."""
    l1, l2 = geo.thigh_length, geo.shank_length
    lower, upper = geo.q_lower[:, 2], geo.q_upper[:, 2]
    bent = np.minimum(np.maximum(np.abs(lower), np.abs(upper)), np.pi)
    straight = np.where((lower <= 0) & (upper >= 0), 0.0, np.minimum(np.abs(lower), np.abs(upper)))
    straight = np.minimum(straight, np.pi)
    d_min = np.sqrt(np.maximum(l1 * l1 + l2 * l2 + 2 * l1 * l2 * np.cos(bent), 0.0))
    d_max = np.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * np.cos(straight))
    return d_min, d_max


def leg_ik(p: np.ndarray, geo: LegGeometry) -> tuple[np.ndarray, np.ndarray]:
    """p: (4k, 3) foot-centre targets relative to the abad axis origins, trunk frame [m], for k
    sets of the four legs (k = 1 usually).

    Returns q: (4k, 3) joint angles [rad] (knee bent backwards) and reachable: (4k,) bool, False
    where the target had to be clamped onto the workspace boundary.
    """
    p = np.ascontiguousarray(p, dtype=float)
    if not geo.analytic:
        return _chain_ik(p, geo)
    d_min, d_max = reach_limits(geo)
    sets = len(p) // len(geo.side)
    y0 = np.tile(geo.side * geo.abad_offset, sets)
    return leg_ik_rows(p, y0, geo.thigh_length, geo.shank_length, np.tile(d_min, sets), np.tile(d_max, sets))


@njit(cache=True)
def leg_ik_rows(p, y0, l1, l2, d_min, d_max):
    """The IK kernel with the geometry spelled out per row: p (m, 3) targets [m]; y0 (m,) signed
    abad offsets side·l_abad [m]; l1, l2 thigh and shank lengths [m]; d_min, d_max (m,) reach
    limits [m]. Returns q (m, 3) [rad] and reachable (m,)."""
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    leg_sq = py * py + pz * pz - y0 * y0
    reachable = leg_sq > MIN_LEG_PLANE_SQ
    leg_len = np.sqrt(np.maximum(leg_sq, MIN_LEG_PLANE_SQ))
    abad = np.arctan2(pz, py) - np.arctan2(-leg_len, y0)
    abad = (abad + np.pi) % (2 * np.pi) - np.pi

    dist = np.hypot(px, leg_len)
    clamped = np.minimum(np.maximum(dist, d_min + REACH_MARGIN), d_max - REACH_MARGIN)
    reachable &= np.abs(clamped - dist) <= REACH_MARGIN
    scale = clamped / np.maximum(dist, REACH_MARGIN)
    x, length = px * scale, leg_len * scale

    cos_knee = (clamped * clamped - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    knee = -np.arccos(np.minimum(np.maximum(cos_knee, -1.0), 1.0))
    hip = np.arctan2(-x, length) - np.arctan2(l2 * np.sin(knee), l1 + l2 * np.cos(knee))
    q = np.empty_like(p)
    q[:, 0], q[:, 1], q[:, 2] = abad, hip, knee
    return q, reachable


def leg_jacobian(q: np.ndarray, geo: LegGeometry) -> np.ndarray:
    """q: (4, 3) joint angles (abad, hip, knee) [rad] -> (4, 3, 3) d(foot centre relative to the
    abad axis origin, trunk frame)/d(abad, hip, knee) [m/rad], row = coordinate, column = joint.

    With p = R_x(θa)·(x, y0, z) as in leg_fk: ∂x/∂θh = z, ∂z/∂θh = -x, ∂x/∂θk = -l2 cos(θh + θk),
    ∂z/∂θk = l2 sin(θh + θk), so ∂p/∂θa = (0, -p_z, p_y), ∂p/∂θh = (z, s·x, -c·x) and
    ∂p/∂θk = (-l2 cos(θh + θk), -s·l2 sin(θh + θk), c·l2 sin(θh + θk)), c, s = cos θa, sin θa."""
    q = np.asarray(q, dtype=float)
    if not geo.analytic:
        return np.stack([chain_ik.chain_fk(_chain(geo, i), q[i])[1] for i in range(len(q))])
    return _leg_jacobian(q, geo.side * geo.abad_offset, geo.thigh_length, geo.shank_length)


@njit(cache=True)
def _leg_jacobian(q, y0, l1, l2):
    out = np.empty((q.shape[0], 3, 3))
    for i in range(q.shape[0]):
        abad, hip, knee = q[i, 0], q[i, 1], q[i, 2]
        c, s = np.cos(abad), np.sin(abad)
        knee_x, knee_z = -l2 * np.cos(hip + knee), l2 * np.sin(hip + knee)
        x, z = -l1 * np.sin(hip) - knee_z, -l1 * np.cos(hip) + knee_x
        out[i, 0, 0], out[i, 1, 0], out[i, 2, 0] = 0.0, -(s * y0[i] + c * z), c * y0[i] - s * z
        out[i, 0, 1], out[i, 1, 1], out[i, 2, 1] = z, s * x, -c * x
        out[i, 0, 2], out[i, 1, 2], out[i, 2, 2] = knee_x, -s * knee_z, c * knee_z
    return out
