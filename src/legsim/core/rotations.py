"""Rotation helpers (numpy only). Quaternions are (w, x, y, z), as in MuJoCo."""

import math

import numpy as np
from numba import njit


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """quat: (4,) unit quaternion (w, x, y, z) -> (3, 3) rotation matrix (body to world)."""
    w, x, y, z = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_to_rpy(quat: np.ndarray) -> np.ndarray:
    """quat: (..., 4) (w, x, y, z) -> (..., 3) roll, pitch, yaw [rad] (ZYX Tait-Bryan angles)."""
    q = np.asarray(quat, dtype=float)
    if q.ndim == 1:  # one quaternion: scalar math is ~20x faster than array ops on 4 numbers
        return quat_to_rpy_kernel(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


@njit(cache=True)
def quat_to_rpy_kernel(quat: np.ndarray) -> np.ndarray:
    """(4,) (w, x, y, z) -> (3,) roll, pitch, yaw [rad]; compiled, for use inside other kernels."""
    return np.array(_rpy(quat[0], quat[1], quat[2], quat[3]))


@njit(cache=True)
def _rpy(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(min(1.0, max(-1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def rot_x(angle: float) -> np.ndarray:
    """(3, 3) rotation about x by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """(3, 3) rotation about y by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(angle: float) -> np.ndarray:
    """(3, 3) rotation about z by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def quat_from_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """axis: (3,) rotation axis (normalised here), angle [rad] -> (4,) quaternion (w, x, y, z)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
