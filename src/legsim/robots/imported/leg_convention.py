"""legsim's joint convention on an imported leg, and the checks that a leg can walk (numpy only).

legsim's convention (core/leg_geometry.py): at q = 0 the leg hangs straight down; the abad turns
about +x, the hip and the knee about +y; a negative knee angle bends the knee backwards. A file
may draw its legs otherwise (folded flat, thigh slanted, axes pointing -y on one side). When a
leg's three axes are along ±x, ±y, ±y (to ``AXIS_TOL``), each joint gets a sign s (-1 where its
axis points the other way) and a zero offset, so that our angle is

    q = s·(q_file − q_written) + q0,    q0 = our angle at the written pose:

the hip's q0 = atan2(−d_x, −d_z) for the thigh d = knee − hip, the knee's q0 = atan2(−e_x, −e_z)
− hip q0 for the shank e = foot − knee (trunk frame, written pose), the abad's 0. The builder
(physics/model/import_file.py) flips the axis and sets MuJoCo's joint ``ref`` to q0, so MuJoCo's qpos
is our q. Other legs keep the file's angles (s = 1, q0 = q_written) and the numeric IK.

The checks, each naming the file, the leg and what is wrong: a zero-length thigh or shank
(shorter than ``MIN_LINK_M``), a knee axis through the hip (parallel to the thigh: the knee
cannot change the leg's length), a foot on the knee axis, and a knee that only bends forwards.
"""

from dataclasses import dataclass

import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_KINDS, LEGS

AXIS_TOL = 0.05  # [-] largest off-axis component of a unit joint axis taken as along x or y
MIN_LINK_M = 1e-3  # [m] shorter thighs, shanks and axis distances count as zero
WANTED_AXES = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class LegChainPose:
    """One leg at the written pose in legsim's trunk frame: anchor, axis (3, 3) [m] and unit
    axes (abad, hip, knee); foot (3,) foot centre [m]; written_q (3,) [rad]; q_range (3, 2) file
    ranges [rad] (±inf unlimited); joints: the file's joint names; foot_what: where the foot point
    came from (for messages)."""

    anchor: np.ndarray
    axis: np.ndarray
    foot: np.ndarray
    written_q: np.ndarray
    q_range: np.ndarray
    joints: tuple[str, ...]
    foot_what: str


@dataclass(frozen=True)
class JointConvention:
    """Per joint (12,) in JOINT_NAMES order: sign s (±1), zero q0 [rad] (our angle at the written
    pose: MuJoCo's ref), offset q0 − s·q_written [rad] (our angle = s·(file angle) + offset),
    lower and upper ranges in our convention [rad] (±inf unlimited); aligned (4,) bool: the leg's
    axes are along ±x, ±y, ±y (the convention applies)."""

    sign: np.ndarray
    zero: np.ndarray
    offset: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    aligned: np.ndarray


def joint_convention(legs: list[LegChainPose], source: str) -> JointConvention:
    """Check each leg (module docstring) and find its signs and zero offsets."""
    sign, zero, written, lower, upper, aligned = [], [], [], [], [], []
    for leg, pose in zip(LEGS, legs):
        check_leg(leg, pose, source)
        s, q0, ok = _leg_convention(pose)
        ranges = np.sort(s[:, None] * (pose.q_range - pose.written_q[:, None]) + q0[:, None], axis=1)
        if ok and ranges[2, 0] >= 0:
            raise LegsimInputError(
                f"{source}: leg {leg}: the knee (joint {pose.joints[2]!r}) only bends forwards (range "
                f"[{ranges[2, 0]:.3g}, {ranges[2, 1]:.3g}] rad with 0 = straight and negative = bent backwards); "
                f"legsim's gait bends knees backwards"
            )
        for values, value in ((sign, s), (zero, q0), (written, pose.written_q), (lower, ranges[:, 0]),
                              (upper, ranges[:, 1])):
            values.append(value)
        aligned.append(ok)
    sign, zero = np.concatenate(sign), np.concatenate(zero)
    return JointConvention(sign, zero, zero - sign * np.concatenate(written), np.concatenate(lower),
                           np.concatenate(upper), np.array(aligned))


def check_leg(leg: str, pose: LegChainPose, source: str) -> None:
    """LegsimInputError naming the file, the leg and the joints when the leg cannot walk."""
    abad, hip, knee = pose.joints
    thigh, shank = pose.anchor[2] - pose.anchor[1], pose.foot - pose.anchor[2]
    problems = (
        (np.linalg.norm(thigh), f"zero-length thigh: the knee joint {knee!r} sits on the hip joint {hip!r}"),
        (np.linalg.norm(shank), f"zero-length shank: the foot ({pose.foot_what}) is at the knee joint {knee!r}"),
        (_line_distance(pose.anchor[1], pose.anchor[2], pose.axis[2]),
         f"the knee axis (joint {knee!r}) runs through the hip joint {hip!r}, parallel to the thigh: the knee cannot "
         f"change the leg's length"),
        (_line_distance(pose.foot, pose.anchor[2], pose.axis[2]),
         f"the foot ({pose.foot_what}) lies on the knee axis (joint {knee!r}): the knee cannot move it"),
    )
    for size, why in problems:
        if size < MIN_LINK_M:
            raise LegsimInputError(f"{source}: leg {leg}: {why}")


def _leg_convention(pose: LegChainPose) -> tuple[np.ndarray, np.ndarray, bool]:
    """(sign (3,), q0 (3,), aligned) of one leg (module docstring)."""
    along = np.einsum("ij,ij->i", pose.axis, WANTED_AXES)
    off_axis = np.linalg.norm(pose.axis - along[:, None] * WANTED_AXES, axis=1)
    if off_axis.max() > AXIS_TOL:
        return np.ones(3), pose.written_q.copy(), False
    thigh, shank = pose.anchor[2] - pose.anchor[1], pose.foot - pose.anchor[2]
    hip = float(np.arctan2(-thigh[0], -thigh[2]))
    knee = float(np.arctan2(-shank[0], -shank[2])) - hip
    knee = (knee + np.pi) % (2 * np.pi) - np.pi
    return np.sign(along), np.array([0.0, hip, knee]), True


def _line_distance(point: np.ndarray, on_line: np.ndarray, direction: np.ndarray) -> float:
    """Distance [m] from ``point`` to the line through ``on_line`` along the unit ``direction``."""
    rel = point - on_line
    return float(np.linalg.norm(rel - (rel @ direction) * direction))


def describe_convention(conv: JointConvention, joint_names: list[str]) -> list[str]:
    """One note per joint whose angle differs from the file's (flipped or offset), for check-model."""
    notes = []
    for i, name in enumerate(joint_names):
        flipped, offset = conv.sign[i] < 0, conv.offset[i]
        if flipped or abs(offset) > 1e-12:
            shift = f" {'+' if offset >= 0 else '−'} {abs(offset):.4f} rad" if abs(offset) > 1e-12 else ""
            sign = "−" if flipped else ""
            notes.append(f"{name} ({JOINT_KINDS[i % 3]}): legsim's angle = {sign}(file angle){shift}")
    return notes
