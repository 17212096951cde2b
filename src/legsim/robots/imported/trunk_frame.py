"""Which way a robot file's trunk faces: legsim's trunk frame (x forward, y left, z up) from the
file's own, found from where the legs leave the trunk (numpy only).

Most files (REP 103) already use x forward, z up: the four hips lie in a plane normal to z and
spread furthest along x. Others do not (pybullet's laikago.urdf is y up, z forward). The frame is
chosen among the file's axes: up is the axis along which the hips spread least (they sit in a
plane across it), signed so that the legs hang down (the feet at the written pose lie below the
hips; +axis when they do not tell, e.g. legs drawn folded flat); forward is the axis along which
the hips spread most, its + direction forward (a file whose x points backwards walks backwards:
the joint names do not turn the robot round, robot_file.joint_map does). Ties go to z up, x forward.
"""

import numpy as np

HANG_MIN_M = 0.02  # [m] mean foot drop below the hips that says which way is down
AXIS_NAMES = "xyz"


def trunk_rotation(hips_f: np.ndarray, feet_f: np.ndarray) -> np.ndarray:
    """(3, 3) R with v_legsim = R v_file, from the first-joint anchors ``hips_f`` (n, 3) and the
    foot points ``feet_f`` (n, 3) of the legs, in the file's trunk frame [m]."""
    spread = np.ptp(hips_f, axis=0)
    up = _pick(spread, prefer=(2, 1, 0), smallest=True)
    forward = _pick(np.where(np.arange(3) == up, -np.inf, spread), prefer=(0, 1, 2), smallest=False)
    hang = float(np.mean(feet_f[:, up] - hips_f[:, up]))
    up_sign = -1.0 if hang > HANG_MIN_M else 1.0
    x_axis, z_axis = np.eye(3)[forward], up_sign * np.eye(3)[up]
    return np.stack([x_axis, np.cross(z_axis, x_axis), z_axis])


def describe_rotation(rot: np.ndarray) -> str:
    """'' for the identity, else e.g. 'the file's +z is forward, +y is up'."""
    if np.allclose(rot, np.eye(3)):
        return ""
    return f"the file's {_axis(rot[0])} is forward, {_axis(rot[2])} is up (legsim's trunk frame: x forward, z up)"


def _axis(row: np.ndarray) -> str:
    i = int(np.argmax(np.abs(row)))
    return f"{'+' if row[i] > 0 else '-'}{AXIS_NAMES[i]}"


def _pick(values: np.ndarray, prefer: tuple[int, ...], smallest: bool) -> int:
    """Index of the smallest (or largest) value; near-ties (1 %) go to the earlier in ``prefer``."""
    finite = values[np.isfinite(values)]
    best = finite.min() if smallest else finite.max()
    scale = max(float(np.abs(finite).max()), 1e-12)
    return next(i for i in prefer if np.isfinite(values[i]) and abs(values[i] - best) <= 0.01 * scale)
