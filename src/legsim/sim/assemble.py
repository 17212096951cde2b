"""Turn a validated Config into the parts of one run: plant, planner, controller, initial pose."""

from dataclasses import dataclass

import numpy as np

from legsim.control.pid import JointPid, PidGains
from legsim.core.config import Config
from legsim.core.constants import GRAVITY
from legsim.core.layout import JOINT_NAMES, LEGS, per_joint_kind
from legsim.physics.actuator import MotorParams
from legsim.physics.build import build_quadruped_spec
from legsim.physics.contact import ContactParams
from legsim.physics.plant import Plant
from legsim.physics.terrain import make_terrain
from legsim.robots.quadruped import QuadrupedDescription, describe_quadruped
from legsim.task.gait import GaitParams
from legsim.task.kinematics import leg_ik
from legsim.task.planner import PlannerParams, TrotPlanner


@dataclass
class Rig:
    """Everything one run of the quadruped needs, built from its config."""

    cfg: Config
    desc: QuadrupedDescription
    plant: Plant
    planner: TrotPlanner
    pid: JointPid


def assemble(cfg: Config) -> Rig:
    """Build model, plant, planner and joint controller for ``cfg``."""
    desc = describe_quadruped(cfg.robot)
    terrain = make_terrain(cfg.terrain.kind, cfg.terrain.slope_deg, ContactParams(**cfg.contact.model_dump()))
    model = build_quadruped_spec(desc, cfg.sim.physics_dt, terrain).compile()
    plant = Plant(
        model,
        terrain,
        [f"{leg}_foot" for leg in LEGS],
        np.full(len(LEGS), desc.legs.foot_radius),
        list(JOINT_NAMES),
        motor_params(cfg),
    )
    return Rig(cfg, desc, plant, make_planner(cfg, desc), make_pid(cfg))


def make_planner(cfg: Config, desc: QuadrupedDescription) -> TrotPlanner:
    g = cfg.gait
    params = PlannerParams(
        gait=GaitParams(g.step_frequency_hz, g.duty_factor),
        body_height=g.body_height,
        step_height=g.step_height,
        stance_width=g.stance_width,
        raibert_gain=g.raibert_gain,
        max_step_length=g.max_step_length,
    )
    return TrotPlanner(params, desc.legs, cfg.sim.planner_dt)


def motor_params(cfg: Config) -> MotorParams:
    return MotorParams(**cfg.motor.model_dump(), gear_ratio=cfg.robot.gear_ratio)


def make_pid(cfg: Config) -> JointPid:
    """The joint PID; without an explicit torque_limit it saturates at the motors' peak torque."""
    p = cfg.control.pid
    gains = PidGains(
        kp=per_joint_kind(p.kp),
        ki=per_joint_kind(p.ki),
        kd=per_joint_kind(p.kd),
        derivative_cutoff_hz=p.derivative_filter_hz,
        integral_limit=p.integral_limit,
        torque_limit=p.torque_limit if p.torque_limit is not None else motor_params(cfg).peak_torque,
        anti_windup=p.anti_windup,
        back_calculation_gain=p.back_calculation_gain,
    )
    return JointPid(gains, cfg.sim.control_dt)


def standing_pose(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    """Initial qpos (nq,) with a level trunk ``gait.body_height`` above the ground under it and
    every foot resting on the terrain at the static penetration m·g·cos θ / (4k); and the
    foot-centre positions in the heading frame (4, 3) [m]."""
    cfg, geo, terrain = rig.cfg, rig.desc.legs, rig.plant.terrain
    normal = terrain.normal_w
    settle = rig.desc.total_mass * GRAVITY * normal[2] / (len(LEGS) * cfg.contact.stiffness)
    trunk_z = cfg.gait.body_height + float(terrain.height(np.zeros(2)))
    feet_h = rig.planner.nominal_h.copy()
    # foot centre at distance (r - settle) from the plane: n·(trunk + foot_h) = r - settle
    clearance = geo.foot_radius - settle
    feet_h[:, 2] = (clearance - normal[0] * feet_h[:, 0] - normal[1] * feet_h[:, 1]) / normal[2] - trunk_z
    q, _ = leg_ik(feet_h - geo.hip_pos_b, geo)
    qpos = np.zeros(rig.plant.model.nq)
    qpos[0:3] = [0.0, 0.0, trunk_z]
    qpos[3] = 1.0
    qpos[rig.plant.qpos_idx] = q.reshape(-1)
    return qpos, feet_h
