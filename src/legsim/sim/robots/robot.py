"""What a robot brings to the one loop (sim/loop.py): its layout, its MuJoCo model, its motors, its
planner and standing pose, and the leg kinematics its state estimator reads.

A Robot is built from a config and the terrain by the registry (sim/robots/registry.py); the
families are the quadruped (sim/robots/quadruped.py: the parametric robot, the zoo packs and every
imported file) and the biped (sim/robots/biped.py). Everything else in a run — rates, sensors,
buses, estimation, faults, safety, recording, the fall check — is the loop's and is the same for
every robot.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass

import mujoco
import numpy as np

from legsim.core.config import Config
from legsim.core.layout import RobotLayout
from legsim.physics.actuation.motor import MotorParams
from legsim.physics.plant import Plant
from legsim.task.plan import Planner


@dataclass
class Start:
    """A run's start: the planner and the initial configuration qpos (nq,) it stands in."""

    planner: Planner
    qpos: np.ndarray


class Robot(ABC):
    """layout: joints and feet; description: the family's geometry and mass properties (it has
    ``total_mass`` [kg] and ``armature`` [kg·m²]); spec: the MjSpec on the terrain, with the joints
    and actuators named after ``layout.joint_names`` and one site per contact point
    (``contact_sites``, spheres of ``contact_radius`` (n_points,) [m]); preload_currents: start the
    windings at the currents that hold the standing pose (a robot with slow windings sags first)."""

    layout: RobotLayout
    preload_currents: bool = False

    def __init__(self, description, spec: mujoco.MjSpec, contact_sites: list[str], contact_radius: np.ndarray):
        self.description, self.spec = description, spec
        self.contact_sites, self.contact_radius = contact_sites, np.asarray(contact_radius, dtype=float)

    @property
    def total_mass(self) -> float:
        return float(self.description.total_mass)

    @property
    def armature(self) -> float:
        return float(self.description.armature)

    @abstractmethod
    def motor(self, cfg: Config) -> MotorParams:
        """The DC motor of every joint."""

    @abstractmethod
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(q_lower, q_upper) (n_joints,) [rad]."""

    @abstractmethod
    def torque_limit(self, cfg: Config) -> float:
        """The joint controllers' output bound [N·m]."""

    @abstractmethod
    def step_frequency_hz(self, cfg: Config) -> float:
        """Steps per second of the robot's gait (the gain schedule's axis)."""

    @abstractmethod
    def start(self, cfg: Config, plant: Plant) -> Start:
        """The planner and the standing pose on the plant's terrain."""

    @abstractmethod
    def feet_in_trunk(self, q_rad: np.ndarray, qd_rad_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Leg kinematics at the encoder angles q (n_joints,) [rad] and rates qd [rad/s]: each foot's
        centre relative to the trunk centre and its velocity, trunk frame, (n_feet, 3) [m], [m/s]
        (a sole's centre for a flat foot)."""
