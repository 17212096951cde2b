"""Posture plans: all four feet on the ground, the trunk at a height that may ramp.

Used where the robot must not step: at rest during the start-up calibration, for the `stand`
gait, and to lie down in a controlled way after a leg failure. The feet go to their stance
footholds (trunk frame, under the hips) and the trunk height h(t) to its target, both along a
linear ramp over ``ramp_s`` from where they were when the ramp started (feet in swing come down
within the ramp, not at once); joint references come from the leg IK, with q̇_ref the secant to
the next planner tick, as the trot planner does (and, as there, the damped numeric IK for the legs
the cond(M) monitor switched). On a slope the footholds are planned in the ground plane's frame
and mapped into the trunk frame by it (task/quadruped/ground_plane.py), as the trot planner's.
"""

import numpy as np

from legsim.core.leg_geometry import LegGeometry
from legsim.task.quadruped.damped_ik import DampedLegIk
from legsim.task.quadruped.ground_plane import GroundPlane
from legsim.task.quadruped.kinematics import leg_ik
from legsim.task.plan import Plan

ALL_STANCE = np.ones(4, dtype=bool)


class PosturePlanner:
    """footholds_b: (4, 3) foot centres relative to the trunk centre at the start height, trunk
    frame [m] (their z is −(height − foot radius)); geo: leg geometry; dt: planner period [s];
    damped_ik: the switched legs' IK (the trot planner's, TrotPlanner.damped_ik), or None; ground:
    the ground plane's frame the footholds are planned in (the trot planner's), or None (level)."""

    def __init__(self, footholds_b: np.ndarray, geo: LegGeometry, dt: float, damped_ik: DampedLegIk | None = None,
                 ground: GroundPlane | None = None):
        self.footholds_b = np.asarray(footholds_b, dtype=float).copy()
        self.geo, self.dt, self.damped_ik, self.ground = geo, dt, damped_ik, ground
        self.start_height = float(geo.foot_radius - self.footholds_b[:, 2].mean())
        self.target_height, self.start_s, self.ramp_s = self.start_height, 0.0, 0.0
        self.start_feet_b = self._footholds(self.start_height)

    def lower_to(self, height_m: float, now_s: float, ramp_s: float, feet_now_b: np.ndarray | None = None) -> None:
        """From now, ramp the trunk centre height to height_m [m] over ramp_s [s], and the feet from
        feet_now_b (4, 3) [m] (default: where this posture has them now) to their footholds."""
        self.start_feet_b = self.feet_at(now_s) if feet_now_b is None else np.asarray(feet_now_b, dtype=float).copy()
        self.start_height = self.height_at(now_s)
        self.target_height, self.start_s, self.ramp_s = float(height_m), now_s, max(ramp_s, 1e-9)

    def height_at(self, t_s: float) -> float:
        """The trunk centre height above the footholds' ground at t_s [m]."""
        return self.start_height + (self.target_height - self.start_height) * self._progress(t_s)

    def feet_at(self, t_s: float) -> np.ndarray:
        """(4, 3) foot centres relative to the trunk centre, trunk frame, at t_s [m]."""
        target = self._footholds(self.target_height)
        return self.start_feet_b + (target - self.start_feet_b) * self._progress(t_s)

    def update(self, t_s: float) -> Plan:
        """The plan at t_s: q_ref (12,) [rad], q̇_ref (12,) [rad/s], all legs in stance."""
        feet = self.feet_at(t_s)
        q_now, q_next = self._joints(feet), self._joints(self.feet_at(t_s + self.dt))
        return Plan(t_s, q_now, (q_next - q_now) / self.dt, ALL_STANCE.copy(), foot_h=feet)

    def _progress(self, t_s: float) -> float:
        return min(max((t_s - self.start_s) / self.ramp_s, 0.0), 1.0) if self.ramp_s > 0 else 1.0

    def _footholds(self, height_m: float) -> np.ndarray:
        feet = self.footholds_b.copy()
        feet[:, 2] = self.geo.foot_radius - height_m
        return feet

    def _joints(self, feet_b: np.ndarray) -> np.ndarray:
        if self.ground is not None and self.ground.active:
            feet_b = self.ground.to_trunk(feet_b)
        q, _ = leg_ik(feet_b - self.geo.hip_pos_b, self.geo)
        if self.damped_ik is not None and self.geo.analytic:
            self.damped_ik.overwrite(feet_b - self.geo.hip_pos_b, q)
        return q.reshape(-1)
