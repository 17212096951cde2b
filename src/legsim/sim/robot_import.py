"""Import a robot file once: read and check it, map its legs, build and measure it at q = 0,
fit the analytic leg geometry (else keep the measured chain for the numeric IK) and derive the
config defaults it brings (robots/scaling.py)."""

from dataclasses import dataclass, replace

import numpy as np

from legsim.core.config import RobotConfig
from legsim.core.config_robot_file import RobotFileConfig
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.model_file import RobotFile, read_robot_file
from legsim.physics.model_import import (
    ZeroPose,
    build_imported_spec,
    compile_spec,
    foot_links,
    joint_tree,
    load_spec,
    zero_pose,
)
from legsim.physics.terrain import PlaneTerrain
from legsim.robots.imported import ImportedDescription, chain_leg_geometry, fit_leg_geometry
from legsim.robots.leg_mapping import map_legs
from legsim.robots.scaling import motor_defaults, scaled_defaults


@dataclass(frozen=True)
class ImportedRobot:
    """file: the checked file; desc: its description (armature 0: set per run); pose: the legs at
    q = 0; defaults: the config tables it brings; default_radius: foot radius where a foot has no
    sphere [m]; structure: '' when the legs are analytic abad-hip-knee legs, else why not (their
    IK is then numeric)."""

    file: RobotFile
    desc: ImportedDescription
    pose: ZeroPose
    foot_radius: np.ndarray
    defaults: dict
    default_radius: float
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
    mapping = map_legs(tree.parents, options.joint_map, robot.label)
    feet = foot_links(spec, tree, mapping, options.feet, robot.label)
    default_radius = RobotConfig().foot_radius
    built, radii = build_imported_spec(robot, mapping, feet, 0.001, PlaneTerrain(), 0.0, default_radius)
    pose = zero_pose(compile_spec(built, robot.label))
    legs, why = fit_leg_geometry(pose.anchor_b, pose.axis_b, pose.foot_b, radii, pose.q_lower, pose.q_upper)
    if legs is None:  # another layout: the numeric IK on the measured chain
        legs = chain_leg_geometry(pose.anchor_b, pose.axis_b, pose.foot_b, radii, pose.q_lower, pose.q_upper)
    effort = np.array([robot.effort_nm.get(mapping[j], np.nan) for j in JOINT_NAMES])
    velocity = np.array([robot.velocity_rad_s.get(mapping[j], np.nan) for j in JOINT_NAMES])
    desc = ImportedDescription(
        legs=legs, total_mass=pose.total_mass, armature=0.0, label=robot.label, mapping=mapping, feet=feet,
        link_mass=pose.link_mass, repairs=repairs, effort_nm=effort, velocity_rad_s=velocity,
        anchor_b=pose.anchor_b, axis_b=pose.axis_b, foot_b=pose.foot_b, ik_note=why,
    )
    return ImportedRobot(robot, desc, pose, radii, _defaults(desc), default_radius, why)


def _defaults(desc: ImportedDescription) -> dict:
    """robot.* geometry as measured (documentation in the resolved config, and what the config's
    checks use), motors from the file's limits, gait and gains scaled to its size."""
    geo = desc.legs
    leg_m = geo.thigh_length + geo.shank_length
    robot = {
        "hip_offset_x": round(float(np.abs(geo.hip_pos_b[:, 0]).mean()), 6),
        "hip_offset_y": round(float(np.abs(geo.hip_pos_b[:, 1]).mean()), 6),
        "abad_link_length": round(geo.abad_offset, 6),
        "thigh_length": round(geo.thigh_length, 6),
        "shank_length": round(geo.shank_length, 6),
        "foot_radius": round(geo.foot_radius, 6),
    }
    for j, name in enumerate(("abad_range_rad", "hip_range_rad", "knee_range_rad")):
        low, high = float(geo.q_lower[:, j].max()), float(geo.q_upper[:, j].min())
        if np.isfinite(low) and np.isfinite(high):
            robot[name] = [round(low, 6), round(high, 6)]
    hip_z = float(geo.hip_pos_b[:, 2].mean())
    tables = scaled_defaults(desc.total_mass, leg_m, geo.foot_radius, hip_z)
    tables["robot"] = robot
    tables.update(motor_defaults(desc.effort_nm, desc.velocity_rad_s))
    return tables
