"""Turn a validated Config into the parts of one run: plant, planner, controller, initial pose."""

from dataclasses import dataclass

import numpy as np

from legsim.control.base import JointController
from legsim.core.config import Config
from legsim.core.constants import GRAVITY
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.actuation.motor import MotorParams
from legsim.physics.actuation.params import actuator_extras, friction_params
from legsim.physics.contact.layer import contact_params
from legsim.physics.model.cache import ModelCache
from legsim.physics.plant import Plant
from legsim.physics.terrain.surfaces import make_terrain
from legsim.robots.quadruped import QuadrupedDescription
from legsim.sim.controllers import JointModel, make_controller
from legsim.sim.robots.registry import build_robot
from legsim.task.quadruped.gait import GaitParams
from legsim.task.quadruped.kinematics import leg_ik
from legsim.task.quadruped.planner import PlannerParams, TrotPlanner


@dataclass
class Rig:
    """Everything one run of the quadruped needs, built from its config."""

    cfg: Config
    desc: QuadrupedDescription
    plant: Plant
    planner: TrotPlanner
    joint_model: JointModel
    controller: JointController


def assemble(cfg: Config, models: ModelCache | None = None) -> Rig:
    """Build model, plant, planner and joint controller for ``cfg``; with ``models`` (a campaign
    worker's cache) the MuJoCo model is compiled once per robot, terrain and physics step."""
    terrain = make_terrain(cfg.terrain)
    desc, spec = build_robot(cfg, terrain)  # robot.source: sim/robots/registry.py
    model = spec.compile() if models is None else models.get(model_key(cfg), spec.compile)
    plant = Plant(
        model,
        terrain,
        [f"{leg}_foot" for leg in LEGS],
        np.full(len(LEGS), desc.legs.foot_radius),
        list(JOINT_NAMES),
        motor_params(cfg),
        actuator_extras(cfg.actuator, desc.armature),
        friction_params(cfg.actuator),
        contact=contact_params(cfg.contact),
    )
    planner = make_planner(cfg, desc, terrain.height if cfg.terrain.perception else None)
    joint_model = measure_joint_model(cfg, desc, plant, planner)
    return Rig(cfg, desc, plant, planner, joint_model, make_controller(cfg, joint_model))


def model_key(cfg: Config) -> str:
    """The config the compiled MuJoCo model depends on (robot and its file options, terrain and
    its contact material, physics step) as one string: runs with equal keys can share a model."""
    sections = (cfg.robot, cfg.robot_file, cfg.terrain, cfg.contact)
    return "\n".join(s.model_dump_json() for s in sections) + f"\n{cfg.sim.physics_dt!r}"


def measure_joint_model(cfg: Config, desc: QuadrupedDescription, plant: Plant, planner: TrotPlanner) -> JointModel:
    """Nominal joint inertias: the diagonal of M(q) at the standing pose (link inertias about
    the joint axis plus the reflected rotor inertia); limits from the robot and motor config."""
    qpos, _ = _standing_qpos(cfg, desc, plant, planner)
    plant.set_state(qpos)
    plant.begin_step()
    inertia = np.diag(plant.observe(mass_matrix=True).mass_matrix)[plant.dof_idx].copy()
    inertia += desc.armature - plant.model.dof_armature[plant.dof_idx]  # a free backlash gear holds its rotor apart
    motor = motor_params(cfg)
    limit = cfg.control.torque_limit if cfg.control.torque_limit is not None else motor.peak_torque
    geo = desc.legs
    return JointModel(
        inertia=inertia,
        q_lower=geo.q_lower.reshape(-1).copy(),
        q_upper=geo.q_upper.reshape(-1).copy(),
        torque_limit=np.full(len(JOINT_NAMES), float(limit)),
        no_load_speed=motor.no_load_speed,
        step_frequency_hz=cfg.gait.step_frequency_hz,
        joint_names=JOINT_NAMES,
    )


def make_planner(cfg: Config, desc: QuadrupedDescription, ground_height=None) -> TrotPlanner:
    """The trot planner; ground_height: world xy (k, 2) -> heights (k,) [m], a perfect terrain
    map (``terrain.perception``), or None for a blind planner."""
    g = cfg.gait
    params = PlannerParams(
        gait=GaitParams(g.step_frequency_hz, g.duty_factor),
        body_height=g.body_height,
        step_height=g.step_height,
        stance_width=g.stance_width,
        raibert_gain=g.raibert_gain,
        max_step_length=g.max_step_length,
    )
    return TrotPlanner(params, desc.legs, cfg.sim.planner_dt, ground_height)


def motor_params(cfg: Config) -> MotorParams:
    return MotorParams(**cfg.motor.model_dump(), gear_ratio=cfg.robot.gear_ratio)


def standing_pose(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    """Initial qpos (nq,) with a level trunk ``gait.body_height`` above the ground under it and
    every foot resting on the terrain at the static penetration m·g·cos θ / (4k); and the
    foot-centre positions in the heading frame (4, 3) [m]."""
    return _standing_qpos(rig.cfg, rig.desc, rig.plant, rig.planner)


def _standing_qpos(cfg: Config, desc: QuadrupedDescription, plant: Plant, planner: TrotPlanner):
    geo, terrain = desc.legs, plant.terrain
    normal = terrain.normal_w
    settle = desc.total_mass * GRAVITY * normal[2] / (len(LEGS) * cfg.contact.stiffness)
    trunk_z = cfg.gait.body_height + float(terrain.height(np.zeros(2)))
    feet_h = planner.nominal_h.copy()
    # foot centre at distance (r - settle) from the plane: n·(trunk + foot_h) = r - settle
    clearance = geo.foot_radius - settle
    feet_h[:, 2] = (clearance - normal[0] * feet_h[:, 0] - normal[1] * feet_h[:, 1]) / normal[2] - trunk_z
    q, _ = leg_ik(feet_h - geo.hip_pos_b, geo)
    qpos = np.zeros(plant.model.nq)
    qpos[0:3] = [0.0, 0.0, trunk_z]
    qpos[3] = 1.0
    qpos[plant.qpos_idx] = q.reshape(-1)
    return qpos, feet_h
