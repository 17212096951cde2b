"""The parts of one biped run (``robot.source = "builtin:biped"``): plant, walker, controller and
the initial standing pose."""

from dataclasses import dataclass

import numpy as np

from legsim.control.base import JointController
from legsim.core.biped_layout import BIPED_JOINT_NAMES, BIPED_LEGS, CORNERS
from legsim.core.config import Config
from legsim.core.constants import GRAVITY
from legsim.physics.actuation.motor import MotorParams
from legsim.physics.actuation.params import actuator_extras, friction_params
from legsim.physics.model.build_biped import build_biped_spec
from legsim.physics.contact.layer import contact_params
from legsim.physics.plant import Plant
from legsim.physics.terrain.surfaces import make_terrain
from legsim.robots.biped import BipedDescription, describe_biped
from legsim.sim.controllers import JointModel, make_controller
from legsim.task.biped.ik import leg_ik
from legsim.task.biped.walker import BipedWalker, WalkParams

CONTACT_SITES = [f"{leg}_foot_{corner}" for leg in BIPED_LEGS for corner in CORNERS]


@dataclass
class BipedRig:
    cfg: Config
    desc: BipedDescription
    plant: Plant
    walker: BipedWalker
    joint_model: JointModel
    controller: JointController
    qpos0: np.ndarray


def biped_motor(cfg: Config) -> MotorParams:
    """The biped's joint motor: current limit = torque_limit / (Kt N), Ke = Kt (SI)."""
    b = cfg.biped
    return MotorParams(b.resistance, b.inductance, b.kt, b.kt, b.supply_voltage, b.torque_limit / (b.kt * b.gear_ratio),
                       b.gear_ratio)


def assemble_biped(cfg: Config) -> BipedRig:
    desc = describe_biped(cfg.biped)
    terrain = make_terrain(cfg.terrain)
    model = build_biped_spec(desc, cfg.sim.physics_dt, terrain).compile()
    plant = Plant(model, terrain, CONTACT_SITES, np.full(len(CONTACT_SITES), desc.contact_radius),
                  list(BIPED_JOINT_NAMES), biped_motor(cfg), actuator_extras(cfg.actuator, desc.armature),
                  friction_params(cfg.actuator), contact=contact_params(cfg.contact))
    slope = np.arctan2(-terrain.normal_w[0], terrain.normal_w[2])  # plane rising along +x
    ground = terrain.height_at
    qpos, com_offset = _standing_qpos(cfg, desc, plant, ground, slope)
    walker = BipedWalker(walk_params(cfg), desc.legs, cfg.sim.planner_dt, com_offset, ground, slope)
    plant.set_state(qpos)
    plant.begin_step()
    inertia = np.diag(plant.observe(mass_matrix=True).mass_matrix)[plant.dof_idx].copy()
    limit = cfg.control.torque_limit or cfg.biped.torque_limit
    joint_model = JointModel(inertia, desc.legs.q_lower.reshape(-1).copy(), desc.legs.q_upper.reshape(-1).copy(),
                             np.full(12, float(limit)), biped_motor(cfg).no_load_speed, 1.0 / (2 * cfg.biped.step_s),
                             BIPED_JOINT_NAMES)
    return BipedRig(cfg, desc, plant, walker, joint_model, make_controller(cfg, joint_model), qpos)


def walk_params(cfg: Config) -> WalkParams:
    b = cfg.biped
    return WalkParams(
        speed=cfg.command.vx, step_s=b.step_s, double_support_fraction=b.double_support_fraction,
        step_width=b.step_width, step_height=b.step_height, start_s=b.walk_start_s, end_s=cfg.sim.duration_s - 0.5,
        com_height=b.com_height, preview_s=b.preview_s, preview_r=b.preview_r, capture_gain=b.capture_gain,
        ankle_gain=b.ankle_gain, ankle_leak_s=b.ankle_leak_s, zmp_outward=b.zmp_outward,
    )


def _standing_qpos(cfg: Config, desc: BipedDescription, plant: Plant, ground, slope: float):
    """(qpos (nq,), COM minus torso origin (3,) [m]): feet flat at ±width/2, sunk by the static
    penetration m g / (8 k), COM ``com_height`` above the ground; the COM offset from the model."""
    from legsim.task.biped.ik import rot_y

    b = cfg.biped
    sink = desc.total_mass * GRAVITY / (len(CONTACT_SITES) * cfg.contact.stiffness)
    feet = np.array([[0.0, y, ground(0.0, y) - sink] for y in (b.step_width / 2, -b.step_width / 2)])
    offset = np.array([0.0, 0.0, 0.0])
    qpos = np.zeros(plant.model.nq)
    qpos[3] = 1.0
    for _ in range(50):  # the COM offset depends on the leg posture it sets: a fixed point
        torso = np.array([0.0, 0.0, b.com_height + ground(0.0, 0.0)]) - offset
        qpos[0:3] = torso
        for leg in range(2):
            q, _ = leg_ik(feet[leg] - torso, rot_y(-slope), desc.legs, leg)
            qpos[plant.qpos_idx[6 * leg:6 * leg + 6]] = q
        plant.set_state(qpos)
        new = plant.data.subtree_com[plant.model.body("trunk").id] - torso
        if np.max(np.abs(new - offset)) < 1e-10:
            break
        offset = new
    return qpos, offset
