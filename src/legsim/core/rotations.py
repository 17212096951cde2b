"""Rotation helpers (numpy only). Quaternions are (w, x, y, z), as in MuJoCo."""

import math

import numpy as np
from numba import njit


@njit(cache=True)
def quat_to_rpy(quat: np.ndarray) -> np.ndarray:
    """(4,) unit quaternion (w, x, y, z) -> (3,) roll, pitch, yaw [rad] (ZYX Tait-Bryan angles)."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(min(1.0, max(-1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def quat_to_rot(quat: np.ndarray) -> np.ndarray:
    """(4,) unit quaternion (w, x, y, z) -> (3, 3) rotation matrix R (world <- body)."""
    w, x, y, z = quat.tolist()
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rot_to_quat(rot: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix R (world <- body) of a turn under a half turn -> (4,) unit quaternion
    (w, x, y, z), w > 0 (the inverse of quat_to_rot there)."""
    w = 0.5 * math.sqrt(max(1.0 + float(np.trace(rot)), 1e-12))
    return np.array([w, (rot[2, 1] - rot[1, 2]) / (4 * w), (rot[0, 2] - rot[2, 0]) / (4 * w),
                     (rot[1, 0] - rot[0, 1]) / (4 * w)])


@njit(cache=True)
def quat_matrix(quat: np.ndarray) -> np.ndarray:
    """quat_to_rot for compiled kernels: (4,) (w, x, y, z) -> (3, 3) R (world <- body)."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def body_z_axis(quat: np.ndarray) -> np.ndarray:
    """(4,) (w, x, y, z) -> (3,) the body's z axis in the world frame (third column of R)."""
    w, x, y, z = quat.tolist()
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def world_yaw_rate(quat: np.ndarray, angvel_b: np.ndarray) -> float:
    """Rate of turn about the world z axis [rad/s]: the z component of R·ω_b, with quat (4,)
    (w, x, y, z) and body rates angvel_b (3,) [rad/s]."""
    w, x, y, z = quat.tolist()
    wx, wy, wz = angvel_b.tolist()
    return 2 * (x * z - w * y) * wx + 2 * (y * z + w * x) * wy + (1 - 2 * (x * x + y * y)) * wz


def rot_z(angle: float) -> np.ndarray:
    """(3, 3) rotation about z by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def quat_from_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """axis: (3,) rotation axis (normalised here), angle [rad] -> (4,) quaternion (w, x, y, z)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
