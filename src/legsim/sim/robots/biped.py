"""The biped family in the loop (``robot.source = "builtin:biped"``): the Nao-class robot of
robots/biped.py, its own DC motors (``biped.*``), four contact points at each sole's corners and
the ZMP-preview walker (task/biped/).

Standing pose: feet flat at ±step_width/2, sunk by the static penetration m g / (8 k), the COM
``biped.com_height`` above the ground; the COM's offset from the torso origin comes from the
model at that posture (a fixed point: the offset depends on the leg posture it sets).
"""

import numpy as np

from legsim.core.biped_geometry import CORNERS
from legsim.core.config import Config
from legsim.core.constants import GRAVITY
from legsim.core.layout import BIPED
from legsim.physics.actuation.motor import MotorParams
from legsim.physics.model.build_biped import build_biped_spec
from legsim.physics.plant import Plant
from legsim.robots.biped import describe_biped
from legsim.sim.robots.robot import Robot, Start
from legsim.task.biped.ik import leg_fk, leg_ik, rot_y
from legsim.task.biped.locomotion import BipedPlanner
from legsim.task.biped.walker import BipedWalker, WalkParams

FIXED_POINT_STEPS = 50  # iterations for the standing pose's COM offset
VELOCITY_STEP_S = 1e-6  # [s] the sole velocities by a central difference of the leg FK along q̇


class BipedRobot(Robot):
    layout = BIPED
    preload_currents = True  # L/R = 3 ms: a robot started at zero current sags and bounces first

    def __init__(self, cfg: Config, terrain):
        description = describe_biped(cfg.biped)
        sites = [f"{leg}_foot_{corner}" for leg in BIPED.legs for corner in CORNERS]
        super().__init__(description, build_biped_spec(description, cfg.sim.physics_dt, terrain), sites,
                         np.full(len(sites), description.contact_radius))

    def motor(self, cfg: Config) -> MotorParams:
        """The biped's joint motor: current limit = torque_limit / (Kt N), Ke = Kt (SI)."""
        b = cfg.biped
        return MotorParams(b.resistance, b.inductance, b.kt, b.kt, b.supply_voltage,
                           b.torque_limit / (b.kt * b.gear_ratio), b.gear_ratio)

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        geo = self.description.legs
        return geo.q_lower.reshape(-1).copy(), geo.q_upper.reshape(-1).copy()

    def torque_limit(self, cfg: Config) -> float:
        return cfg.control.torque_limit or cfg.biped.torque_limit

    def step_frequency_hz(self, cfg: Config) -> float:
        return 1.0 / (2 * cfg.biped.step_s)

    def start(self, cfg: Config, plant: Plant) -> Start:
        terrain = plant.terrain
        slope = float(np.arctan2(-terrain.normal_w[0], terrain.normal_w[2]))  # plane rising along +x
        qpos, com_offset = self._standing_qpos(cfg, plant, terrain.height_at, slope)
        walker = BipedWalker(walk_params(cfg), self.description.legs, cfg.sim.planner_dt, com_offset,
                             terrain.height_at, slope)
        return Start(BipedPlanner(walker), qpos)

    def feet_in_trunk(self, q_rad: np.ndarray, qd_rad_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        geo, h = self.description.legs, VELOCITY_STEP_S
        pos, vel = np.empty((2, 3)), np.empty((2, 3))
        for leg in range(2):
            q, qd = q_rad[6 * leg:6 * leg + 6], qd_rad_s[6 * leg:6 * leg + 6]
            pos[leg] = leg_fk(q, geo, leg)[0]
            vel[leg] = (leg_fk(q + h * qd, geo, leg)[0] - leg_fk(q - h * qd, geo, leg)[0]) / (2 * h)
        return pos, vel

    def _standing_qpos(self, cfg: Config, plant: Plant, ground, slope: float) -> tuple[np.ndarray, np.ndarray]:
        """(qpos (nq,), COM minus torso origin (3,) [m])."""
        b, desc = cfg.biped, self.description
        sink = desc.total_mass * GRAVITY / (len(self.contact_sites) * cfg.contact.stiffness)
        feet = np.array([[0.0, y, ground(0.0, y) - sink] for y in (b.step_width / 2, -b.step_width / 2)])
        offset = np.zeros(3)
        qpos = np.zeros(plant.model.nq)
        qpos[3] = 1.0
        trunk = plant.model.body("trunk").id
        for _ in range(FIXED_POINT_STEPS):
            torso = np.array([0.0, 0.0, b.com_height + ground(0.0, 0.0)]) - offset
            qpos[0:3] = torso
            for leg in range(2):
                q, _ = leg_ik(feet[leg] - torso, rot_y(-slope), desc.legs, leg)
                qpos[plant.qpos_idx[6 * leg:6 * leg + 6]] = q
            plant.set_state(qpos)
            new = plant.data.subtree_com[trunk] - torso
            if np.max(np.abs(new - offset)) < 1e-10:
                break
            offset = new
        return qpos, offset


def walk_params(cfg: Config) -> WalkParams:
    b = cfg.biped
    return WalkParams(
        speed=cfg.command.vx, step_s=b.step_s, double_support_fraction=b.double_support_fraction,
        step_width=b.step_width, step_height=b.step_height, start_s=b.walk_start_s, end_s=cfg.sim.duration_s - 0.5,
        com_height=b.com_height, preview_s=b.preview_s, preview_r=b.preview_r, capture_gain=b.capture_gain,
        ankle_gain=b.ankle_gain, ankle_leak_s=b.ankle_leak_s, zmp_outward=b.zmp_outward,
    )
