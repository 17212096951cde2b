"""What the loop gives a planner and what a planner gives back, for every robot.

The loop (sim/loop.py) calls ``planner.update(view)`` at the planner rate with a PlannerView it
fills from the robot side (the estimate, the encoder angles) and from perception (where the robot
stands on a perfect map of the terrain, and the centre of pressure of the foot forces, which a
robot measures with foot force sensors); the planner returns a Plan: the joint references at the
tick with their rates (the controller interpolates between ticks), the feet it plans to stand on
and, where it has them, its COM and ZMP references.
"""

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from legsim.core.state import RobotState


@dataclass
class PlannerView:
    """One planner tick's inputs. time_s [s]; state: the robot-side RobotState (estimated trunk
    pose and twist, encoder angles; its model arrays M(q), bias and foot Jacobians are the
    simulator's); command (3,): vx, vy [m/s] (heading frame), yaw rate [rad/s], ramped;
    com_w, com_vel_w (3,): the whole robot's centre of mass and its velocity in the estimate's
    world frame [m], [m/s]; cop_w (2,): centre of pressure of the vertical foot forces, world xy
    [m] (NaN while no foot is loaded); perceived_pos_w (3,), perceived_yaw [rad]: the trunk's pose
    on the terrain map (perception; the truth)."""

    time_s: float
    state: RobotState
    command: np.ndarray
    com_w: np.ndarray
    com_vel_w: np.ndarray
    cop_w: np.ndarray
    perceived_pos_w: np.ndarray
    perceived_yaw: float


@dataclass
class Plan:
    """Planner output at ``time_s`` [s]: q_ref, qd_ref (n_joints,) [rad], [rad/s]; stance
    (n_feet,) bool, the planned support feet; foot_h (n_feet, 3): foot targets in the heading
    frame [m] (quadruped planners); com_ref_w (3,), zmp_ref_w (2,): COM and ZMP references, world
    [m] (planners that plan them; else None); dynamic_balance: whether the gait is dynamic (its
    stability is judged by the capture point, not the COM projection); slip (n_feet,) bool: the
    feet the planner's slip detection flags (planners that detect slip; else None); foot_force_w
    (n_feet, 3): the stance forces a force controller planned [N, world] (the feed-forward maps them
    to joint torques in place of the gravity share; None: the gravity share)."""

    time_s: float
    q_ref: np.ndarray
    qd_ref: np.ndarray
    stance: np.ndarray
    foot_h: np.ndarray | None = None
    com_ref_w: np.ndarray | None = None
    zmp_ref_w: np.ndarray | None = None
    dynamic_balance: bool = False
    slip: np.ndarray | None = None
    foot_force_w: np.ndarray | None = None


class Planner(Protocol):
    """The task layer of one robot, as the loop drives it."""

    walk_from_s: float  # when walking starts or started [s] (inf: standing); the command ramps from it

    def update(self, view: PlannerView) -> Plan:
        """The plan at view.time_s."""

    def set_gait(self, kind: str, t_s: float) -> str:
        """Change the gait from t_s [s]; returns what changed, for the run's events (a
        LegsimInputError for a gait the planner does not have)."""

    def leg_failed(self, t_s: float, joints: np.ndarray, response: str) -> list[str]:
        """The motors of ``joints`` (n_joints,) bool stopped at t_s: respond as
        control.safety.leg_failure_response says; returns the events to log."""

    def conditioning(self, above: np.ndarray) -> bool:
        """The cond(M) monitor's legs above their threshold (n_legs,) bool; returns whether the
        planner switches those legs' IK (the response the events name)."""
