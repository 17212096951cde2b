"""Trot planner: gait clock, stance and swing foot targets, foot placement and leg IK.

Targets are planned in the heading frame H (origin at the trunk centre, z up, x along the trunk's
heading) with the ground assumed ``body_height`` below the trunk centre, and handed to the IK as
trunk-frame targets, so the stance legs hold the trunk parallel to that ground. Stance feet move backwards at the commanded velocity; swing
feet follow the cycloid of :mod:`legsim.task.swing` from their lift-off point to the Raibert
touch-down point with zero velocity relative to the ground at both ends.

Each update returns the joint references at this tick and at the next one, so the controller
can interpolate between planner ticks (q_ref(t) = q_ref + qd_ref·(t - t_plan)).
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from legsim.core.leg_geometry import LegGeometry
from legsim.task.gait import GaitParams, is_stance, leg_phase, swing_progress_of
from legsim.task.kinematics import leg_ik_rows, reach_limits
from legsim.task.placement import raibert_touchdown, yaw_velocity
from legsim.task.swing import swing_point


@dataclass(frozen=True)
class PlannerParams:
    """gait: phase schedule; body_height: trunk centre above ground [m]; step_height: swing apex
    [m]; stance_width: extra lateral foot offset [m]; raibert_gain [s]; max_step_length [m]."""

    gait: GaitParams
    body_height: float
    step_height: float
    stance_width: float
    raibert_gain: float
    max_step_length: float


@dataclass
class Plan:
    """Planner output at ``time_s``: q_ref, qd_ref (12,) [rad], [rad/s]; stance (4,) bool
    (planned support legs); foot_h (4, 3) foot-centre targets in the heading frame [m]."""

    time_s: float
    q_ref: np.ndarray
    qd_ref: np.ndarray
    stance: np.ndarray
    foot_h: np.ndarray


class TrotPlanner:
    """Holds the gait phase and the per-leg stance/swing anchors; ``update`` once per tick."""

    def __init__(self, params: PlannerParams, geo: LegGeometry, dt: float):
        self.params, self.geo, self.dt = params, geo, dt
        self.nominal_h = nominal_footholds(params, geo)
        d_min, d_max = reach_limits(geo)
        twice = lambda a: np.concatenate([a, a])  # noqa: E731 - rows for 'now' and 'next tick'
        self._ik8 = (twice(geo.side * geo.abad_offset), geo.thigh_length, geo.shank_length, twice(d_min), twice(d_max))
        self._hip8, self._q_lower8, self._q_upper8 = twice(geo.hip_pos_b), twice(geo.q_lower), twice(geo.q_upper)
        self.reset()

    def reset(self, foot_h: np.ndarray | None = None) -> None:
        """Restart the gait with all feet in stance at ``foot_h`` (4, 3) [m] (default: nominal)."""
        start = self.nominal_h if foot_h is None else np.asarray(foot_h, dtype=float)
        self.tick = 0  # planner ticks since the start
        self.stance = np.ones(4, dtype=bool)
        self.stance_pos_h = start.copy()
        self.liftoff_h = start.copy()
        self.touchdown_h = start.copy()

    def update(self, time_s: float, v_heading: np.ndarray, yaw_rate: float, command: np.ndarray) -> Plan:
        """v_heading: (3,) measured trunk velocity in the heading frame [m/s]; yaw_rate: measured
        [rad/s]; command: (3,) vx, vy [m/s], yaw rate [rad/s]."""
        p, gait = self.params, self.params.gait
        feet, stance = np.empty((8, 3)), np.empty(4, dtype=np.bool_)
        # the phase from an integer tick count: accumulating f·dt drifts and makes uneven steps
        phase = round(self.tick * gait.step_frequency_hz * self.dt, 9)
        _plan_tick(
            phase, gait.phase_offset, gait.step_frequency_hz, gait.duty_factor, gait.stance_duration_s,
            gait.swing_duration_s, self.dt,
            np.array([command[0], command[1], 0.0]), float(command[2]), np.asarray(v_heading, dtype=float),
            float(yaw_rate),
            self.nominal_h, p.raibert_gain, p.max_step_length, p.step_height,
            self.stance, self.stance_pos_h, self.liftoff_h, self.touchdown_h, feet, stance,
        )
        self.stance, self.tick = stance, self.tick + 1
        q = self.joint_targets(feet)
        if _roll_compensation(feet, q, stance, self.geo.foot_radius):  # the stance feet roll
            self.stance_pos_h[stance] = feet[4:][stance]
            q = self.joint_targets(feet)
        return Plan(time_s, q[:4].reshape(-1), ((q[4:] - q[:4]) / self.dt).reshape(-1), stance, feet[:4])

    def joint_targets(self, foot_h: np.ndarray) -> np.ndarray:
        """(8, 3) foot targets (the four legs now and one tick later), used as trunk-frame targets
        -> (8, 3) joint angles within the joint limits [rad]."""
        q, _ = leg_ik_rows(foot_h - self._hip8, *self._ik8)
        return np.minimum(np.maximum(q, self._q_lower8), self._q_upper8)


@njit(cache=True)
def _plan_tick(
    phase, phase_offset, frequency, duty, stance_s, swing_s, dt, v_cmd, yaw_rate, v_measured, yaw_measured,
    nominal, raibert_gain, max_step, step_height, stance_prev, stance_pos, liftoff, touchdown, feet, stance,
):
    """One planner tick on the per-leg state (stance_pos, liftoff, touchdown (4, 3), updated in
    place): writes stance (4,) and feet (8, 3), the targets now (rows 0-3) and one tick later."""
    for i in range(4):
        stance[i] = is_stance(leg_phase(phase, phase_offset[i]), duty)
        if stance_prev[i] and not stance[i]:
            liftoff[i] = stance_pos[i]
        elif stance[i] and not stance_prev[i]:
            stance_pos[i] = touchdown[i]
    touchdown[:] = raibert_touchdown(
        nominal, v_cmd, yaw_rate, v_measured, yaw_measured, stance_s, raibert_gain, max_step
    )
    for i in range(4):
        if stance[i]:  # moving back under the trunk at the commanded velocity
            feet[i] = stance_pos[i]
            feet[i + 4] = stance_pos[i] - (v_cmd + yaw_velocity(stance_pos[i], yaw_rate)) * dt
            stance_pos[i] = feet[i + 4]
            continue
        land_vel = -(v_cmd + yaw_velocity(touchdown[i], yaw_rate))  # at rest on the ground on landing
        for row, ahead in ((i, 0.0), (i + 4, frequency * dt)):
            progress = swing_progress_of(leg_phase(phase, phase_offset[i]) + ahead, duty)
            feet[row] = swing_point(liftoff[i], touchdown[i], progress, step_height, land_vel, swing_s)


@njit(cache=True)
def _roll_compensation(feet, q, stance, radius):
    """A spherical foot of radius r that rolls without slipping carries its centre along the
    ground by r·(rotation of the shank): v_x = r·(θ̇_hip + θ̇_knee) for rotation about y and
    v_y = -r·θ̇_abad about x (trunk level). Shift the stance feet's next-tick targets (rows 4-7)
    by that much so the trunk moves at the commanded velocity, not faster. q: (8, 3) joint
    angles of the uncorrected targets. Returns whether any foot was shifted."""
    shifted = False
    for i in range(4):
        if stance[i]:
            feet[i + 4, 0] += radius * ((q[i + 4, 1] + q[i + 4, 2]) - (q[i, 1] + q[i, 2]))
            feet[i + 4, 1] -= radius * (q[i + 4, 0] - q[i, 0])
            shifted = True
    return shifted


def nominal_footholds(params: PlannerParams, geo: LegGeometry) -> np.ndarray:
    """(4, 3) nominal foot centres in the heading frame: under the hips, ``abad_offset +
    stance_width`` outwards, foot centre a foot radius above the ground [m]."""
    lateral = geo.side * (geo.abad_offset + params.stance_width)
    feet = geo.hip_pos_b + np.stack([np.zeros(4), lateral, np.zeros(4)], axis=1)
    feet[:, 2] = -(params.body_height - geo.foot_radius)
    return feet
