"""Joint and foot layouts of the robots, shared by every layer.

A layout names a robot's legs, the kinds of joint each leg has (in order from the trunk out) and
how many contact points each foot carries. Joint vectors are leg-major in ``legs`` order (for the
quadruped (12,): FL_abad, FL_hip, FL_knee, FR_abad, ...); per-foot arrays follow ``legs``; contact
points are foot-major (the biped's sole corners: L_foot_FL, L_foot_FR, L_foot_RL, L_foot_RR, R_...).

Two layouts exist: the quadruped's (the parametric robot, the zoo packs and every imported robot
file, whose legs are mapped onto it) and the biped's. Config values given per joint kind (a gain
list ``[abad, hip, knee]``) are checked and spread with the layout of the robot they apply to.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class RobotLayout:
    """legs: leg (= foot) names; joint_kinds: each leg's joints from the trunk out; points_per_foot:
    contact points on each foot (1 for a spherical foot, 4 for a sole's corners)."""

    name: str
    legs: tuple[str, ...]
    joint_kinds: tuple[str, ...]
    points_per_foot: int = 1

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(f"{leg}_{kind}" for leg in self.legs for kind in self.joint_kinds)

    @property
    def n_joints(self) -> int:
        return len(self.legs) * len(self.joint_kinds)

    @property
    def n_points(self) -> int:
        return len(self.legs) * self.points_per_foot

    @cached_property
    def point_foot(self) -> np.ndarray:
        """(n_points,) int: the foot each contact point belongs to."""
        return np.repeat(np.arange(len(self.legs)), self.points_per_foot)

    def per_kind(self, values, key: str = "value") -> np.ndarray:
        """A scalar or one value per joint kind -> (n_joints,) [same unit]; ValueError naming
        ``key`` and the kinds for a list of another length."""
        arr = np.asarray(values, dtype=float)
        if arr.ndim == 0:
            return np.full(self.n_joints, float(arr))
        if arr.shape != (len(self.joint_kinds),):
            raise ValueError(per_kind_message(self, key, values))
        return np.tile(arr, len(self.legs))

    def joints_of(self, leg: str | None = None, joint: str | None = None) -> np.ndarray:
        """(n_joints,) bool: the joints of ``leg``, or the one ``joint`` (neither: none)."""
        if joint is not None:
            return np.array([name == joint for name in self.joint_names])
        if leg is not None:
            return np.array([name.startswith(leg + "_") for name in self.joint_names])
        return np.zeros(self.n_joints, dtype=bool)

    def points_of(self, foot_values: np.ndarray) -> np.ndarray:
        """Per-foot values (n_feet, ...) repeated for each of the foot's contact points."""
        return np.repeat(foot_values, self.points_per_foot, axis=0)


def per_kind_message(layout: RobotLayout, key: str, values) -> str:
    kinds = ", ".join(layout.joint_kinds)
    shown = list(values) if isinstance(values, (tuple, list)) else values
    return (f"{key} = {shown}: the {layout.name} has {len(layout.joint_kinds)} joint kinds ({kinds}); "
            f"give one value for all joints or a list of {len(layout.joint_kinds)}")


QUADRUPED = RobotLayout("quadruped", ("FL", "FR", "RL", "RR"), ("abad", "hip", "knee"), 1)
BIPED = RobotLayout("biped", ("L", "R"), ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"), 4)


def layout_of(robot_source: str) -> RobotLayout:
    """The layout of a ``robot.source``: the biped's for builtin:biped, else the quadruped's (the
    zoo packs and imported files are mapped onto it)."""
    return BIPED if robot_source == "builtin:biped" else QUADRUPED


# The quadruped's layout as constants, for the code that only ever handles the quadruped's legs
LEGS = QUADRUPED.legs
JOINT_KINDS = QUADRUPED.joint_kinds
N_LEGS = len(LEGS)
JOINT_NAMES = QUADRUPED.joint_names

# +1 for legs on the left (+y) side, -1 for the right side: (4,)
LEG_SIDE = np.array([1.0, -1.0, 1.0, -1.0])
# +1 for front legs (+x), -1 for rear legs: (4,)
LEG_FRONT = np.array([1.0, 1.0, -1.0, -1.0])
# Trot: diagonal pairs (FL, RR) and (FR, RL) half a cycle apart: (4,) phase offsets [cycles]
TROT_PHASE_OFFSET = np.array([0.0, 0.5, 0.5, 0.0])
