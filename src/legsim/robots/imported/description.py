"""An imported robot as the loop and the task layer see it (numpy only): how the builder turns
the file into legsim's robot (ImportPlan), and the leg geometry measured from the built robot at
q = 0 (in legsim's joint convention, robots/imported/leg_convention.py: the legs hang straight down).

Analytic legs: the leg matches the abad-hip-knee structure of core/leg_geometry.py when, in the
trunk frame at q = 0, the abad axis is +x, the hip and knee axes are +y, the hip axis meets the
abad axis's height (any offset along x and y), the knee straight below the hip and the foot
straight below the knee in the leg's plane (any sideways offsets: they add up to the abad
offset, per leg where the legs differ: laikago's left hips sit 2.3 mm further out than its
right ones), with the same thigh and shank lengths on all four legs (to ``STRUCTURE_TOL_M``,
0.1 mm: files round their angles, e.g. 1.57079 for π/2). The link offsets are then the measured
ones.
"""

from dataclasses import dataclass, field

import numpy as np

from legsim.core.layout import N_LEGS
from legsim.core.leg_geometry import LegGeometry
from legsim.robots.imported.leg_convention import JointConvention

STRUCTURE_TOL_M = 1e-4  # [m] and [-] for unit axes


@dataclass(frozen=True)
class ImportPlan:
    """What the builder (physics/model/import_file.py) does to the file: mapping our joint -> the
    file's joint; feet leg -> foot link; foot_pos_link (4, 3) foot centres in the foot links'
    frames [m]; foot_radius (4,) [m]; trunk_rot (3, 3) v_legsim = R·v_file for the trunk frame;
    convention: each joint's sign, zero and range in legsim's convention."""

    mapping: dict[str, str]
    feet: dict[str, str]
    foot_pos_link: np.ndarray
    foot_radius: np.ndarray
    trunk_rot: np.ndarray
    convention: JointConvention


@dataclass(frozen=True)
class ImportedDescription:
    """legs: the analytic leg geometry; total_mass [kg]; armature: reflected rotor inertia per
    joint [kg·m²]; label: the file; mapping: our joint -> file joint; feet: leg -> foot link;
    link_mass: link -> [kg]; repairs: warnings about what the import changed; effort_nm and
    velocity_rad_s: (12,) file limits (nan where the file gives none); anchor_b, axis_b (12, 3)
    and foot_b (4, 3): the legs at q = 0 in the trunk frame [m] (for the numeric IK)."""

    legs: LegGeometry
    total_mass: float
    armature: float
    label: str
    mapping: dict[str, str]
    feet: dict[str, str]
    link_mass: dict[str, float]
    repairs: list[str] = field(default_factory=list)
    effort_nm: np.ndarray = field(default_factory=lambda: np.full(12, np.nan))
    velocity_rad_s: np.ndarray = field(default_factory=lambda: np.full(12, np.nan))
    anchor_b: np.ndarray = field(default_factory=lambda: np.zeros((12, 3)))
    axis_b: np.ndarray = field(default_factory=lambda: np.zeros((12, 3)))
    foot_b: np.ndarray = field(default_factory=lambda: np.zeros((4, 3)))
    ik_note: str = ""  # why the legs are not analytic (their IK is then numeric); '' when they are
    warnings: list[str] = field(default_factory=list)  # joint names that contradict the legs' positions
    notes: list[str] = field(default_factory=list)  # how the import read the file (trunk frame, joint signs)


def fit_leg_geometry(anchor_b: np.ndarray, axis_b: np.ndarray, foot_b: np.ndarray, foot_radius: np.ndarray,
                     q_lower: np.ndarray, q_upper: np.ndarray) -> tuple[LegGeometry | None, str]:
    """(LegGeometry, '') when the legs match the analytic structure (module docstring), else
    (None, why not). anchor_b, axis_b: (12, 3) [m]; foot_b: (4, 3) [m]; foot_radius (4,) [m];
    q_lower, q_upper (12,) [rad]."""
    anchors, axes = anchor_b.reshape(N_LEGS, 3, 3), axis_b.reshape(N_LEGS, 3, 3)
    want = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    if np.abs(axes - want).max() > STRUCTURE_TOL_M:
        return None, "joint axes at q = 0 are not abad +x, hip +y, knee +y"
    hip_to_knee = anchors[:, 2] - anchors[:, 1]
    knee_to_foot = foot_b - anchors[:, 2]
    side = np.sign(anchors[:, 0, 1])
    offsets = side * (foot_b[:, 1] - anchors[:, 0, 1])  # abad axis to foot, sideways, outwards > 0
    l1, l2 = -hip_to_knee[:, 2], -knee_to_foot[:, 2]
    checks = (
        (np.abs(anchors[:, 1, 2] - anchors[:, 0, 2]).max(), "the hip axis is above or below the abad axis"),
        (np.abs(hip_to_knee[:, 0]).max(), "the knee is not straight below the hip at q = 0"),
        (np.abs(knee_to_foot[:, 0]).max(), "the foot is not straight below the knee at q = 0"),
        (np.ptp(l1) + np.ptp(l2) + np.ptp(foot_radius), "the four legs differ in their lengths"),
    )
    for error, why in checks:
        if error > STRUCTURE_TOL_M:
            return None, why
    if np.any(side == 0) or min(l1.min(), l2.min()) <= 0:
        return None, "a hip lies on the trunk's centre plane or a link points up"
    hip_pos = anchors[:, 0].copy()
    hip_pos[:, 0] = anchors[:, 1, 0]  # any point of the abad axis: the one level with the hip axis
    return LegGeometry(
        hip_pos_b=hip_pos, side=side, abad_offset=float(offsets.mean()) if np.ptp(offsets) <= STRUCTURE_TOL_M
        else offsets, thigh_length=float(l1.mean()),
        shank_length=float(l2.mean()), foot_radius=float(foot_radius.mean()),
        q_lower=q_lower.reshape(N_LEGS, 3).copy(), q_upper=q_upper.reshape(N_LEGS, 3).copy(),
    ), ""


def chain_leg_geometry(anchor_b: np.ndarray, axis_b: np.ndarray, foot_b: np.ndarray, foot_radius: np.ndarray,
                       q_lower: np.ndarray, q_upper: np.ndarray) -> LegGeometry:
    """Legs of any 3-joint layout, for the numeric IK: the chain at q = 0 (same arguments as
    fit_leg_geometry), with the scalar lengths measured at q = 0 for foot placement and reach:
    abad offset = lateral distance from the abad anchor to the foot, thigh = |knee − hip|,
    shank = |foot − knee| (each the mean over the legs)."""
    anchors, axes = anchor_b.reshape(N_LEGS, 3, 3), axis_b.reshape(N_LEGS, 3, 3)
    side = np.sign(anchors[:, 0, 1])
    return LegGeometry(
        hip_pos_b=anchors[:, 0].copy(), side=side,
        abad_offset=float(np.abs(foot_b[:, 1] - anchors[:, 0, 1]).mean()),
        thigh_length=float(np.linalg.norm(anchors[:, 2] - anchors[:, 1], axis=1).mean()),
        shank_length=float(np.linalg.norm(foot_b - anchors[:, 2], axis=1).mean()),
        foot_radius=float(foot_radius.mean()),
        q_lower=q_lower.reshape(N_LEGS, 3).copy(), q_upper=q_upper.reshape(N_LEGS, 3).copy(),
        chain_anchor_b=anchors.copy(), chain_axis_b=axes.copy(), chain_foot_b=foot_b.copy(),
    )
