"""Raibert-style foot placement for a commanded planar velocity and yaw rate.

Touch-down point in the heading frame (x forward, z up), relative to the trunk centre:

    p_td = p_nominal + (v_cmd + ω_cmd × p_nominal)·T_stance/2 + k·(v_measured - v_cmd)

The first term centres the stance on the nominal foothold, the second corrects velocity errors
(Raibert 1986). The horizontal offset from p_nominal is bounded by ``max_offset``.
"""

import numpy as np


def raibert_touchdown(p_nominal, v_cmd, yaw_rate_cmd, v_measured, stance_duration, gain, max_offset):
    """p_nominal: (4, 3) nominal footholds [m]; v_cmd, v_measured: (3,) heading-frame trunk
    velocities [m/s]; yaw_rate_cmd [rad/s]; stance_duration [s]; gain k [s]; max_offset [m].
    Returns (4, 3) touch-down points [m] (z copied from p_nominal)."""
    omega = np.array([0.0, 0.0, yaw_rate_cmd])
    v_feet = np.asarray(v_cmd) + np.cross(omega, p_nominal)  # (4, 3)
    error = np.asarray(v_measured) - np.asarray(v_cmd)
    offset = v_feet * stance_duration / 2.0 + gain * error
    offset[:, 2] = 0.0
    norm = np.linalg.norm(offset, axis=1, keepdims=True)
    offset *= np.minimum(1.0, max_offset / np.maximum(norm, 1e-12))
    return p_nominal + offset
