"""Turn a validated Config into the parts of one run, for every robot: the robot (its layout,
model and family, sim/robots/), the plant on the terrain, the planner with the standing pose it
starts from, the joint model the controllers may know, and the joint controller."""

from dataclasses import dataclass

import numpy as np

from legsim.control.base import JointController
from legsim.core.config import Config
from legsim.physics.actuation.params import actuator_extras, friction_params
from legsim.physics.contact.layer import contact_params, material_patches
from legsim.physics.model.cache import ModelCache
from legsim.physics.plant import Plant
from legsim.physics.terrain.surfaces import make_terrain
from legsim.sim.controllers import JointModel, make_controller
from legsim.sim.robots.registry import build_robot
from legsim.sim.robots.robot import Robot
from legsim.task.plan import Planner


@dataclass
class Rig:
    """Everything one run needs, built from its config; qpos0 (nq,): the standing pose it starts in;
    qvel0 (nv,): its velocity there (None: at rest)."""

    cfg: Config
    robot: Robot
    plant: Plant
    planner: Planner
    qpos0: np.ndarray
    joint_model: JointModel
    controller: JointController
    qvel0: np.ndarray | None = None


def assemble(cfg: Config, models: ModelCache | None = None) -> Rig:
    """Build model, plant, planner and joint controller for ``cfg``; with ``models`` (a campaign
    worker's cache) the MuJoCo model is compiled once per robot, terrain and physics step."""
    terrain = make_terrain(cfg.terrain)
    robot = build_robot(cfg, terrain)  # robot.source: sim/robots/registry.py
    model = robot.spec.compile() if models is None else models.get(model_key(cfg), robot.spec.compile)
    plant = Plant(
        model,
        terrain,
        robot.contact_sites,
        robot.contact_radius,
        list(robot.layout.joint_names),
        robot.motor(cfg),
        actuator_extras(cfg.actuator, robot.armature),
        friction_params(cfg.actuator),
        contact=contact_params(cfg.contact),
        patches=material_patches(cfg.terrain.patches, cfg.contact),
    )
    start = robot.start(cfg, plant)
    joint_model = measure_joint_model(cfg, robot, plant, start.qpos)
    return Rig(cfg, robot, plant, start.planner, start.qpos, joint_model, make_controller(cfg, joint_model))


def model_key(cfg: Config) -> str:
    """The config the compiled MuJoCo model depends on (robot and its file options, terrain and
    its contact material, physics step) as one string: runs with equal keys can share a model."""
    sections = (cfg.robot, cfg.robot_file, cfg.biped, cfg.terrain, cfg.contact)
    return "\n".join(s.model_dump_json() for s in sections) + f"\n{cfg.sim.physics_dt!r}"


def measure_joint_model(cfg: Config, robot: Robot, plant: Plant, qpos: np.ndarray) -> JointModel:
    """Nominal joint inertias: the diagonal of M(q) at the standing pose ``qpos`` (link inertias
    about the joint axis plus the reflected rotor inertia); limits from the robot and its motors."""
    plant.set_state(qpos)
    plant.begin_step()
    inertia = np.diag(plant.observe(mass_matrix=True).mass_matrix)[plant.dof_idx].copy()
    inertia += robot.armature - plant.model.dof_armature[plant.dof_idx]  # a free backlash gear holds its rotor apart
    q_lower, q_upper = robot.joint_limits()
    motor = robot.motor(cfg)
    return JointModel(
        inertia=inertia,
        q_lower=q_lower,
        q_upper=q_upper,
        torque_limit=np.full(robot.layout.n_joints, float(robot.torque_limit(cfg))),
        no_load_speed=motor.no_load_speed,
        step_frequency_hz=robot.step_frequency_hz(cfg),
        joint_names=robot.layout.joint_names,
        layout=robot.layout,
        electrical_lag_s=motor.inductance / motor.resistance,
    )
