"""Raibert-style foot placement for a commanded planar velocity and yaw rate.

Touch-down point in the heading frame (x forward, z up), relative to the trunk centre:

    p_td = p_nominal + (v_cmd + ω_cmd × p_nominal)·T_stance/2 + k·(v_measured - v_cmd)

The first term centres the stance on the nominal foothold, the second corrects velocity errors
(Raibert 1986). The horizontal offset from p_nominal is bounded by ``max_offset``.
"""

import numpy as np
from numba import njit


def raibert_touchdown(p_nominal, v_cmd, yaw_rate_cmd, v_measured, stance_duration, gain, max_offset):
    """p_nominal: (4, 3) nominal footholds [m]; v_cmd, v_measured: (3,) heading-frame trunk
    velocities [m/s]; yaw_rate_cmd [rad/s]; stance_duration [s]; gain k [s]; max_offset [m].
    Returns (4, 3) touch-down points [m] (z copied from p_nominal)."""
    return raibert_kernel(
        np.ascontiguousarray(p_nominal, dtype=float), np.asarray(v_cmd, dtype=float), float(yaw_rate_cmd),
        np.asarray(v_measured, dtype=float), float(stance_duration), float(gain), float(max_offset),
    )


@njit(cache=True)
def raibert_kernel(p_nominal, v_cmd, yaw_rate, v_measured, stance_duration, gain, max_offset):
    out = p_nominal.copy()
    for i in range(p_nominal.shape[0]):
        off_x = (v_cmd[0] - yaw_rate * p_nominal[i, 1]) * stance_duration / 2 + gain * (v_measured[0] - v_cmd[0])
        off_y = (v_cmd[1] + yaw_rate * p_nominal[i, 0]) * stance_duration / 2 + gain * (v_measured[1] - v_cmd[1])
        scale = min(1.0, max_offset / max(np.hypot(off_x, off_y), 1e-12))
        out[i, 0] += scale * off_x
        out[i, 1] += scale * off_y
    return out


@njit(cache=True)
def yaw_velocity(point: np.ndarray, yaw_rate: float) -> np.ndarray:
    """Velocity ω ẑ × p of a point (3,) [m] turning at ``yaw_rate`` [rad/s] about z: (3,) [m/s]."""
    return np.array([-yaw_rate * point[1], yaw_rate * point[0], 0.0])
