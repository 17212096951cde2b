"""Trot planner: gait clock, stance and swing foot targets, foot placement and leg IK.

Targets are planned in the heading frame H (origin at the trunk centre, z up, x along the trunk's
heading) with the ground assumed ``body_height`` below the trunk centre, then turned into the
trunk frame (see :func:`attitude_correction`); by default they are used as trunk-frame targets,
so the stance legs hold the trunk level. Stance feet move backwards at the commanded velocity; swing
feet follow the cycloid of :mod:`legsim.task.swing` from their lift-off point to the Raibert
touch-down point with zero velocity relative to the ground at both ends.

Each update returns the joint references at this tick and at the next one, so the controller
can interpolate between planner ticks (q_ref(t) = q_ref + qd_ref·(t - t_plan)).
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from legsim.core.leg_geometry import LegGeometry
from legsim.core.rotations import rot_x, rot_y
from legsim.task.gait import GaitParams, is_stance, leg_phase, swing_progress_of
from legsim.task.kinematics import leg_ik_rows, reach_limits
from legsim.task.placement import raibert_kernel, yaw_velocity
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
    attitude_gain: float = 0.0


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
        self.phase = 0.0  # [cycles]
        self.stance = np.ones(4, dtype=bool)
        self.stance_pos_h = start.copy()
        self.liftoff_h = start.copy()
        self.touchdown_h = start.copy()

    def update(self, time_s: float, roll_pitch: np.ndarray, v_heading: np.ndarray, command: np.ndarray) -> Plan:
        """roll_pitch: (2,) measured trunk roll, pitch [rad]; v_heading: (3,) measured trunk
        velocity in the heading frame [m/s]; command: (3,) vx, vy [m/s], yaw rate [rad/s]."""
        p, gait = self.params, self.params.gait
        feet, stance = np.empty((8, 3)), np.empty(4, dtype=np.bool_)
        _plan_tick(
            self.phase, gait.phase_offset, gait.step_frequency_hz, gait.duty_factor, self.dt,
            np.array([command[0], command[1], 0.0]), float(command[2]), np.asarray(v_heading, dtype=float),
            self.nominal_h, p.raibert_gain, p.max_step_length, p.step_height,
            self.stance, self.stance_pos_h, self.liftoff_h, self.touchdown_h, feet, stance,
        )
        self.stance, self.phase = stance, self.phase + gait.step_frequency_hz * self.dt
        q = self.joint_targets(feet, roll_pitch)
        return Plan(time_s, q[:4].reshape(-1), ((q[4:] - q[:4]) / self.dt).reshape(-1), stance, feet[:4])

    def joint_targets(self, foot_h: np.ndarray, roll_pitch: np.ndarray) -> np.ndarray:
        """(8, 3) heading-frame foot targets (the four legs now and one tick later) -> (8, 3) joint
        angles within the joint limits [rad]."""
        foot_b = foot_h if self.params.attitude_gain == 0.0 else foot_h @ attitude_correction(
            roll_pitch, self.params.attitude_gain
        ).T
        q, _ = leg_ik_rows(foot_b - self._hip8, *self._ik8)
        return np.minimum(np.maximum(q, self._q_lower8), self._q_upper8)


@njit(cache=True)
def _plan_tick(
    phase, phase_offset, frequency, duty, dt, v_cmd, yaw_rate, v_measured, nominal, raibert_gain, max_step,
    step_height, stance_prev, stance_pos, liftoff, touchdown, feet, stance,
):
    """One planner tick on the per-leg state (stance_pos, liftoff, touchdown (4, 3), updated in
    place): writes stance (4,) and feet (8, 3), the targets now (rows 0-3) and one tick later."""
    stance_s, swing_s = duty / frequency, (1.0 - duty) / frequency
    for i in range(4):
        stance[i] = is_stance(leg_phase(phase, phase_offset[i]), duty)
        if stance_prev[i] and not stance[i]:
            liftoff[i] = stance_pos[i]
        elif stance[i] and not stance_prev[i]:
            stance_pos[i] = touchdown[i]
    touchdown[:] = raibert_kernel(nominal, v_cmd, yaw_rate, v_measured, stance_s, raibert_gain, max_step)
    for i in range(4):
        if stance[i]:  # moving back under the trunk at the commanded velocity
            feet[i] = stance_pos[i]
            feet[i + 4] = stance_pos[i] - (v_cmd + yaw_velocity(stance_pos[i], yaw_rate)) * dt
            stance_pos[i] = feet[i + 4]
            continue
        for row, ahead in ((i, 0.0), (i + 4, frequency * dt)):
            progress = swing_progress_of(leg_phase(phase, phase_offset[i]) + ahead, duty)
            feet[row] = swing_point(liftoff[i], touchdown[i], progress, step_height, -v_cmd, swing_s)


def attitude_correction(roll_pitch: np.ndarray, gain: float) -> np.ndarray:
    """(3, 3) rotation applied to heading-frame targets to get trunk-frame targets.

    gain = 0: the targets are used in the trunk frame as they are, so the stance legs hold the
    trunk parallel to the ground plane they assume (attitude is stiffly controlled). gain = 1:
    targets are rotated by the measured roll/pitch into the trunk frame (p_b = R_rpᵀ p_H), which
    places feet correctly in the world but leaves the attitude uncontrolled. In between, the
    trunk is levelled with a fraction (1 - gain) of the leg stiffness.
    """
    if gain == 0.0:
        return np.eye(3)
    roll, pitch = gain * np.asarray(roll_pitch)
    return (rot_y(pitch) @ rot_x(roll)).T


def nominal_footholds(params: PlannerParams, geo: LegGeometry) -> np.ndarray:
    """(4, 3) nominal foot centres in the heading frame: under the hips, ``abad_offset +
    stance_width`` outwards, foot centre a foot radius above the ground [m]."""
    lateral = geo.side * (geo.abad_offset + params.stance_width)
    feet = geo.hip_pos_b + np.stack([np.zeros(4), lateral, np.zeros(4)], axis=1)
    feet[:, 2] = -(params.body_height - geo.foot_radius)
    return feet
