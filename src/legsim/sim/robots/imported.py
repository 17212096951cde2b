"""Import a robot file once: read and check it, measure it as written, find its trunk frame and
its legs by geometry, put its joints into legsim's convention, build and measure it at q = 0, fit
the analytic leg geometry (else keep the measured chain for the numeric IK) and derive the config
defaults it brings (robots/imported/scaling.py), each derived value checked where it is derived, with a
message naming the file and what in it is wrong."""

from dataclasses import dataclass, replace

import numpy as np
from pydantic import ValidationError

from legsim.core.config.robot import RobotConfig
from legsim.core.config.robot_file import RobotFileConfig
from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_KINDS, JOINT_NAMES, LEGS
from legsim.physics.model.file_check import RobotFile, read_robot_file
from legsim.physics.model.import_file import (
    JointTree,
    ZeroPose,
    build_imported_spec,
    compile_spec,
    joint_tree,
    leaf_link,
    load_spec,
    zero_pose,
)
from legsim.physics.model.measure import FileKinematics, foot_point, measure_file
from legsim.physics.terrain.surfaces import PlaneTerrain
from legsim.robots.imported.description import ImportedDescription, ImportPlan, chain_leg_geometry, fit_leg_geometry
from legsim.robots.imported.leg_convention import LegChainPose, describe_convention, joint_convention
from legsim.robots.imported.leg_mapping import leaf_chains, map_legs
from legsim.robots.imported.scaling import motor_defaults, scaled_defaults
from legsim.robots.imported.trunk_frame import describe_rotation, trunk_rotation

KNEE_BENT_RAD = -0.01  # [rad] the straightest knee the documented robot.knee_range_rad reaches


@dataclass(frozen=True)
class ImportedRobot:
    """file: the checked file; plan: how it is built; desc: its description (armature 0: set
    per run); pose: the legs at q = 0; defaults: the config tables it brings; structure: '' when
    the legs are analytic abad-hip-knee legs, else why not (their IK is then numeric)."""

    file: RobotFile
    plan: ImportPlan
    desc: ImportedDescription
    pose: ZeroPose
    defaults: dict
    structure: str = ""

    def description(self, armature: float) -> ImportedDescription:
        """The description with the run's reflected rotor inertia [kg·m²] and, for numeric legs, a
        fresh IK warm start (every run starts from the same guess: runs stay deterministic)."""
        legs = self.desc.legs
        if not legs.analytic:
            legs = replace(legs, chain_q_last=np.tile([0.0, 0.7, -1.4], (len(LEGS), 1)))
        return replace(self.desc, armature=armature, legs=legs)


def import_robot_file(source: str, options: RobotFileConfig) -> ImportedRobot:
    """Everything about ``source`` that does not depend on the run; LegsimInputError if it
    cannot be simulated."""
    robot = read_robot_file(source, options.package_paths)
    spec, repairs = load_spec(robot)
    tree = joint_tree(spec, robot.label)
    kin = measure_file(spec, tree, robot.label)
    plan, warnings = import_plan(spec, tree, kin, options, robot.label)
    built = build_imported_spec(robot, plan, 0.001, PlaneTerrain(), 0.0)
    pose = zero_pose(compile_spec(built, robot.label))
    legs, why = fit_leg_geometry(pose.anchor_b, pose.axis_b, pose.foot_b, plan.foot_radius, pose.q_lower, pose.q_upper)
    if legs is None:  # another layout: the numeric IK on the measured chain
        legs = chain_leg_geometry(pose.anchor_b, pose.axis_b, pose.foot_b, plan.foot_radius, pose.q_lower,
                                  pose.q_upper)
    mapping = plan.mapping
    effort = np.array([robot.effort_nm.get(mapping[j], np.nan) for j in JOINT_NAMES])
    velocity = np.array([robot.velocity_rad_s.get(mapping[j], np.nan) for j in JOINT_NAMES])
    notes = [n for n in [describe_rotation(plan.trunk_rot)] if n]
    notes += describe_convention(plan.convention, JOINT_NAMES)
    desc = ImportedDescription(
        legs=legs, total_mass=pose.total_mass, armature=0.0, label=robot.label, mapping=mapping, feet=plan.feet,
        link_mass=pose.link_mass, repairs=repairs, effort_nm=effort, velocity_rad_s=velocity,
        anchor_b=pose.anchor_b, axis_b=pose.axis_b, foot_b=pose.foot_b, ik_note=why, warnings=warnings, notes=notes,
    )
    return ImportedRobot(robot, plan, desc, pose, _defaults(desc), why)


def import_plan(spec, tree: JointTree, kin: FileKinematics, options: RobotFileConfig,
                label: str) -> tuple[ImportPlan, list[str]]:
    """The trunk frame, leg mapping, feet and joint convention of a measured file, and the
    warnings of the mapping (robots/imported/leg_mapping.py)."""
    default_radius = RobotConfig().foot_radius
    chains = leaf_chains(tree.parents)
    hips_f = np.array([kin.anchor[chain[0]] for chain in chains]).reshape(-1, 3)
    ends = [foot_point(kin, leaf_link(spec, tree.body_of[c[-1]]), kin.anchor[c[-1]], default_radius)[0]
            for c in chains]
    rot = trunk_rotation(hips_f, np.array(ends).reshape(-1, 3)) if chains else np.eye(3)
    mapping, warnings = map_legs(chains, hips_f @ rot.T, options.joint_map, label)
    feet, foot_pos, radii, legs = {}, np.zeros((len(LEGS), 3)), np.zeros(len(LEGS)), []
    for i, leg in enumerate(LEGS):
        joints = tuple(mapping[f"{leg}_{kind}"] for kind in JOINT_KINDS)
        feet[leg] = _foot_link(spec, tree, joints[2], options.feet.get(leg), leg, label)
        centre, radii[i], what = foot_point(kin, feet[leg], kin.anchor[joints[2]], default_radius)
        foot_pos[i] = kin.link_rot[feet[leg]].T @ (centre - kin.link_pos[feet[leg]])
        legs.append(LegChainPose(
            anchor=np.array([kin.anchor[j] for j in joints]) @ rot.T,
            axis=np.array([kin.axis[j] for j in joints]) @ rot.T,
            foot=rot @ centre, written_q=np.array([kin.written_q[j] for j in joints]),
            q_range=np.array([kin.range[j] or (-np.inf, np.inf) for j in joints]), joints=joints, foot_what=what,
        ))
    return ImportPlan(mapping, feet, foot_pos, radii, rot, joint_convention(legs, label)), warnings


def _foot_link(spec, tree: JointTree, knee: str, named: str | None, leg: str, label: str) -> str:
    """robot_file.feet's link for the leg, else the leaf link below the knee's link."""
    if named is None:
        return leaf_link(spec, tree.body_of[knee])
    if spec.body(named) is None:
        raise LegsimInputError(f"{label}: robot_file.feet.{leg} = {named!r}: no such link")
    return named


def _defaults(desc: ImportedDescription) -> dict:
    """robot.* geometry as measured (documentation in the resolved config, and what the config's
    checks use), motors from the file's limits, gait and gains scaled to its size. The knee
    range is the part the gait uses (bent backwards: below 0). A derived value RobotConfig
    refuses is an error naming the file and the value (the user did not set it)."""
    geo = desc.legs
    leg_m = geo.thigh_length + geo.shank_length
    robot = {
        "hip_offset_x": round(float(np.abs(geo.hip_pos_b[:, 0]).mean()), 6),
        "hip_offset_y": round(float(np.abs(geo.hip_pos_b[:, 1]).mean()), 6),
        "abad_link_length": round(float(np.mean(geo.abad_offset)), 6),
        "thigh_length": round(geo.thigh_length, 6),
        "shank_length": round(geo.shank_length, 6),
        "foot_radius": round(geo.foot_radius, 6),
    }
    for j, name in enumerate(("abad_range_rad", "hip_range_rad", "knee_range_rad")):
        low, high = float(geo.q_lower[:, j].max()), float(geo.q_upper[:, j].min())
        if j == 2:
            high = min(high, KNEE_BENT_RAD)
        if np.isfinite(low) and np.isfinite(high):
            robot[name] = [round(low, 6), round(high, 6)]
    try:
        RobotConfig.model_validate(robot)
    except ValidationError as err:
        first = err.errors(include_url=False)[0]
        key = ".".join(str(part) for part in first["loc"])
        what = f"robot.{key} = {first['input']}" if key else "robot"
        raise LegsimInputError(f"{desc.label}: the legs measured from it give {what}, which legsim cannot use: "
                               f"{first.get('ctx', {}).get('error', first['msg'])}") from None
    hip_z = float(geo.hip_pos_b[:, 2].mean())
    half_width = float(np.mean(np.abs(geo.hip_pos_b[:, 1]) + geo.abad_offset))
    tables = scaled_defaults(desc.total_mass, leg_m, geo.foot_radius, hip_z, half_width)
    tables["robot"] |= robot
    tables.update(motor_defaults(desc.effort_nm, desc.velocity_rad_s))
    return tables
