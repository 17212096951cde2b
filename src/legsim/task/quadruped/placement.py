"""Raibert-style foot placement for a commanded planar velocity and yaw rate.

Touch-down point in the heading frame (x forward, z up), relative to the trunk centre, with the
hip's velocity u(v, ω) = v + ω ẑ × p_nominal:

    p_td = p_nominal + u(v_cmd, ω_cmd)·T_stance/2 + k·(u(v_meas, ω_meas) - u(v_cmd, ω_cmd))

The first term centres the stance on the nominal foothold, the second corrects velocity errors
(Raibert 1986) of each hip, so a yaw-rate error is corrected like a linear one. The horizontal
offset from p_nominal is bounded by ``max_offset``.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def raibert_touchdown(p_nominal, v_cmd, yaw_cmd, v_measured, yaw_measured, stance_duration, gain, max_offset):
    """p_nominal: (4, 3) nominal footholds [m]; v_cmd, v_measured: (3,) heading-frame trunk
    velocities [m/s]; yaw_cmd, yaw_measured: yaw rates [rad/s]; stance_duration [s]; gain k [s];
    max_offset [m]. Returns (4, 3) touch-down points [m] (z copied from p_nominal)."""
    out = p_nominal.copy()
    for i in range(p_nominal.shape[0]):
        hip_cmd = v_cmd + yaw_velocity(p_nominal[i], yaw_cmd)
        hip_error = v_measured + yaw_velocity(p_nominal[i], yaw_measured) - hip_cmd
        off_x = hip_cmd[0] * stance_duration / 2 + gain * hip_error[0]
        off_y = hip_cmd[1] * stance_duration / 2 + gain * hip_error[1]
        scale = min(1.0, max_offset / max(np.hypot(off_x, off_y), 1e-12))
        out[i, 0] += scale * off_x
        out[i, 1] += scale * off_y
    return out


@njit(cache=True)
def yaw_velocity(point: np.ndarray, yaw_rate: float) -> np.ndarray:
    """Velocity ω ẑ × p of a point (3,) [m] turning at ``yaw_rate`` [rad/s] about z: (3,) [m/s]."""
    return np.array([-yaw_rate * point[1], yaw_rate * point[0], 0.0])
