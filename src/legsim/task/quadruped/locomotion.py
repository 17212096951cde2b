"""The quadruped's planner as the loop drives it (task/plan.py's Planner): which plan runs when.

- the posture planner (all four feet down, task/quadruped/posture.py) from the start until walking
  starts: during the start-up calibration, for the whole run with ``gait.kind = "stand"``, and after
  a lie-down;
- the trot planner (task/quadruped/planner.py) from ``walk_from_s`` on, on its own clock (it starts at
  phase 0 with the feet where the posture has them);
- a gait change while running: "stand" ramps from the trot's feet to the standing footholds over
  STAND_RAMP_S; "trot" walks again (not before the start-up calibration has ended);
- a leg failure with ``leg_failure_response = "lie_down"``: the trunk ramps down to the lie height
  with all feet down, and the robot does not walk again;
- the cond(M) monitor's legs above the threshold plan with the damped numeric IK (both planners).

The trot planner sees the measured trunk velocity in the heading frame (Rz(ψ)ᵀ v, the estimate's
own yaw ψ) and yaw rate, and perceives the terrain under the trunk's true pose.

The ground plane (task/quadruped/ground_plane.py, the trot planner's ``ground``) is fitted each
planner tick through the feet the last plan stood on (leg FK of the encoder angles, carried by the
estimated trunk pose), from the end of the start-up calibration on (before it the attitude
estimate is not yet known, and the plane stays the start pose's); both planners plan in its frame.
"""

import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.core.leg_geometry import LegGeometry
from legsim.core.rotations import rot_z, world_yaw_rate
from legsim.task.plan import Plan, PlannerView
from legsim.task.quadruped.damped_ik import DampedLegIk
from legsim.task.quadruped.kinematics import leg_fk
from legsim.task.quadruped.planner import TrotPlanner
from legsim.task.quadruped.posture import PosturePlanner

GAITS = ("trot", "stand")
STAND_RAMP_S = 0.5  # [s] a change to "stand" while trotting: from the trot's feet to the standing footholds


class QuadrupedPlanner:
    """trot: the trot planner; feet_h: (4, 3) standing foot centres, heading frame [m]; geo: the
    legs; dt: planner period [s]; gait: "trot" or "stand"; calibration_s: how long the robot
    stands still first [s]; body_height: the standing trunk height [m]; damped_ik: whether the
    legs the cond(M) monitor switches plan with the damped numeric IK."""

    def __init__(self, trot: TrotPlanner, feet_h: np.ndarray, geo: LegGeometry, dt: float, gait: str,
                 calibration_s: float, body_height: float, damped_ik: bool):
        self.trot, self.feet_h, self.geo, self.dt = trot, feet_h, geo, dt
        self.calibration_s, self.body_height = calibration_s, body_height
        if damped_ik and geo.analytic:  # legs of another layout are solved numerically already
            trot.damped_ik = DampedLegIk(geo)
        self.posture = self._new_posture()
        self.walk_from_s = calibration_s if gait == "trot" else np.inf
        self.trot_t0: float | None = None  # when the trot planner started [s]
        self.plan: Plan | None = None
        self.lying = False

    def update(self, view: PlannerView) -> Plan:
        t = view.time_s
        if self.trot.ground is not None and self.plan is not None and t >= self.calibration_s:
            self._observe_ground(view)
        if t < self.walk_from_s:
            self.plan = self.posture.update(t)
            return self.plan
        if self.trot_t0 is None:
            self.trot_t0 = t
            self.trot.reset(self.feet_h)
        state = view.state
        v_heading = rot_z(state.base_rpy[2]).T @ state.base_linvel_w
        yaw_rate = world_yaw_rate(state.base_quat, state.base_angvel_b)
        plan = self.trot.update(t - self.trot_t0, v_heading, yaw_rate, view.command, view.perceived_pos_w,
                                view.perceived_yaw)
        plan.time_s += self.trot_t0
        self.plan = plan
        return plan

    def set_gait(self, kind: str, t_s: float) -> str:
        """'stand': while trotting, ramp from the trot's feet to the standing footholds, then stay;
        'trot': walk again from the standing footholds (the trot planner restarts, the command
        ramps up again). The current gait, or trot after a lie-down, changes nothing."""
        if kind not in GAITS:
            raise LegsimInputError(f"gait {kind!r}: the quadruped's gaits are {', '.join(GAITS)}")
        trotting = t_s >= self.walk_from_s
        if kind == "stand":
            if trotting:
                self.posture = self._new_posture()
                self.posture.lower_to(self.body_height, t_s, STAND_RAMP_S, self.plan.foot_h)
            self.walk_from_s = np.inf
        elif not trotting and not self.lying:
            self.walk_from_s, self.trot_t0 = max(t_s, self.calibration_s), None
        return f"gait {kind}"

    def leg_failed(self, t_s: float, joints: np.ndarray, response: str, lie_height_m: float = 0.15,
                   lie_down_s: float = 1.0) -> list[str]:
        """``response`` "lie_down": lower the trunk to lie_height_m [m] over lie_down_s [s] with
        all feet down, from where the feet are, and stay down; "none": carry on."""
        if response != "lie_down":
            return []
        feet_now = None
        if t_s >= self.walk_from_s:  # leaving the trot: start from the feet where the trot has them
            self.posture = self._new_posture()
            feet_now = self.plan.foot_h
        self.posture.lower_to(lie_height_m, t_s, lie_down_s, feet_now)
        self.walk_from_s, self.lying = np.inf, True
        return [f"lying down to {lie_height_m:g} m"]

    def conditioning(self, above: np.ndarray) -> bool:
        damped = self.trot.damped_ik
        if damped is None:
            return False
        damped.switched[:] = above
        return True

    def _observe_ground(self, view: PlannerView) -> None:
        state = view.state
        feet_b = leg_fk(state.q.reshape(4, 3), self.geo) + self.geo.hip_pos_b
        self.trot.ground.observe(feet_b, self.plan.stance, state.base_pos_w, state.base_quat, float(state.base_rpy[2]))

    def _new_posture(self) -> PosturePlanner:
        return PosturePlanner(self.feet_h, self.geo, self.dt, self.trot.damped_ik, self.trot.ground)
