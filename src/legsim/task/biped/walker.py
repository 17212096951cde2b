"""The biped's walking pattern at the planner rate: footsteps -> ZMP reference -> preview control
(COM) -> swing feet -> leg IK -> joint references, with capture-point feedback on the ZMP
reference and an ankle strategy on the stance feet.

Every planner tick (dt) for a walk straight ahead on a plane ``ground_height``:
1. the footstep plan's ZMP reference over the preview horizon, corrected by the capture-point
   error: p_ref' = p_ref + k_ξ (ξ_meas − ξ_ref) (ξ_ref from the preview state, ξ_meas measured);
2. one preview step of the cart-table model: the COM reference (x, y) [m], its height ``com_height``
   above the ground under it;
3. the feet: stance feet on their footholds, the swing foot on biped_swing's trajectory, soles
   parallel to the ground; heading hold: the swing sole turns to world yaw 0 given the measured
   torso yaw, and a stance sole's yaw relative to the torso returns to 0 (turning the torso back);
4. ankle strategy (single support): the stance ankle's pitch/roll offsets follow
   θ̇ = k_a (p_target − p_meas) − θ/T_leak, p_target the corrected reference clamped into the sole
   (a ZMP behind its target tips the sole toe-down, which moves the COP forwards);
5. the torso upright with its origin ``com_offset`` below the COM reference; IK per leg.
The joint references come one tick late so that q̇_ref is the slope to the next tick's pattern.
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numba import njit

from legsim.core.biped_geometry import BipedLegGeometry
from legsim.core.linalg3 import matmul3
from legsim.task.balance import capture_point
from legsim.task.biped.ik import closed_form_ik, leg_ik_dls, rot_x, rot_y, rot_z
from legsim.task.biped.swing import swing_position
from legsim.task.biped.footsteps import FootstepPlan, plan_footsteps, zmp_reference
from legsim.task.biped.zmp_preview import preview_gains, preview_kernel

ANKLE_OFFSET_LIMIT = 0.15  # [rad] bound on the ankle-strategy offsets
YAW_TAU_S = 0.15  # [s] time constant of the heading hold
SOLE_MARGIN_M = 0.015  # [m] the ankle strategy's ZMP target stays this far inside the stance sole


@dataclass(frozen=True)
class WalkParams:
    """speed [m/s]; step_s, double_support_fraction, step_width [m], step_height [m], start_s [s],
    end_s [s] (no step ends later), com_height [m], preview_s [s], preview_r, capture_gain [-],
    ankle_gain [rad/(m·s)], ankle_leak_s [s] (the offsets' return to zero), zmp_outward [m]
    (single-support ZMP outside the foot centre)."""

    speed: float
    step_s: float
    double_support_fraction: float
    step_width: float
    step_height: float
    start_s: float
    end_s: float
    com_height: float
    preview_s: float
    preview_r: float
    capture_gain: float
    ankle_gain: float
    ankle_leak_s: float = 0.05
    zmp_outward: float = 0.0


@dataclass
class BipedPlan:
    """One planner tick: time_s [s]; q_ref, qd_ref (12,) [rad, rad/s]; stance (2,) bool; com_ref
    (3,), zmp_ref (2,) [m] world (the reference after the capture-point correction)."""

    time_s: float
    q_ref: np.ndarray
    qd_ref: np.ndarray
    stance: np.ndarray
    com_ref: np.ndarray
    zmp_ref: np.ndarray


class BipedWalker:
    """The pattern generator's state: footstep plan, cart-table state, ankle offsets."""

    def __init__(self, params: WalkParams, geo: BipedLegGeometry, dt: float, com_offset: np.ndarray,
                 ground_height: Callable[[float, float], float], slope_pitch_rad: float = 0.0):
        self.p, self.geo, self.dt = params, geo, dt
        self.com_offset = np.asarray(com_offset, dtype=float)  # COM minus torso origin (3,) [m]
        self.ground = ground_height
        self.sole_rot = rot_y(-slope_pitch_rad)  # soles parallel to a plane rising along +x
        self.sole_half_size = np.array([geo.foot_length, geo.foot_width]) / 2  # [m]
        self.gains = preview_gains(dt, params.com_height, params.preview_s, r=params.preview_r)
        self.omega = np.sqrt(9.81 / params.com_height)
        self.plan: FootstepPlan = plan_footsteps(params.speed, params.step_s, params.double_support_fraction,
                                                 params.step_width, params.start_s, params.end_s, params.zmp_outward)
        self._footholds = np.array([self._on_ground(xy) for xy in self.plan.feet_xy])  # (n + 1, 2, 3) world [m]
        self.cart = np.zeros((2, 3))
        self.cart[:, 0] = self.plan.feet_xy[0].mean(axis=0)
        self.ankle_offset = np.zeros((2, 2))  # per leg: pitch, roll [rad]
        self._zmp = zmp_reference(self.plan, dt * np.arange(int(np.ceil(params.end_s / dt)) + self.gains.horizon + 2))
        self.yaw_rel = np.zeros(2)  # per foot: sole yaw relative to the torso's reference [rad]
        self._next: tuple | None = None

    def update(self, t: float, com_xy: np.ndarray, com_vel_xy: np.ndarray, zmp_meas: np.ndarray,
               torso_yaw: float) -> BipedPlan:
        """The pattern at tick time t [s] given the measured COM (2,) [m], its velocity (2,)
        [m/s], the measured ZMP (2,) [m] (NaN while airborne) and the torso's yaw [rad]."""
        p = self.p
        k = int(round(t / self.dt))
        future = self._zmp_samples(k + 1, k + 1 + self.gains.horizon)
        g = self.gains
        self.cart, zmp_cmd = corrected_preview(g.K, g.f, g.A, g.B, g.C, self.cart, future, com_xy, com_vel_xy,
                                               p.com_height, self.omega, p.capture_gain)
        stance, feet = self._feet(t + self.dt)
        hold_heading_and_ankles(stance, torso_yaw, zmp_cmd, zmp_meas, feet, self.sole_half_size, p.ankle_gain,
                                p.ankle_leak_s, self.dt, self.yaw_rel, self.ankle_offset)
        com = np.array([*self.cart[:, 0], p.com_height + self.ground(*self.cart[:, 0])])
        q_next = self._joints(com, feet)
        previous = self._next if self._next is not None else (t, q_next, stance, com, zmp_cmd)
        self._next = (t + self.dt, q_next, stance, com, zmp_cmd)
        t0, q0, stance0, com0, zmp0 = previous
        return BipedPlan(t, q0, (q_next - q0) / self.dt, stance0, com0, zmp0)

    def _zmp_samples(self, start: int, stop: int) -> np.ndarray:
        """(stop − start, 2) ZMP reference at ticks start..stop−1 (held after the plan) [m]."""
        if stop <= len(self._zmp):
            return self._zmp[start:stop]
        extra = np.repeat(self._zmp[-1:], stop - len(self._zmp), axis=0)
        return np.concatenate([self._zmp, extra])[start:stop]

    def _feet(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(stance (2,) bool, soles (2, 3) world [m]) at time t."""
        plan, stance, feet = self.plan, np.empty(2, dtype=np.bool_), np.empty((2, 3))
        feet_at(t, plan.start_s, plan.step_s, plan.double_support_s, plan.support, self._footholds, self.p.step_height,
                stance, feet)
        return stance, feet

    def _on_ground(self, xy: np.ndarray) -> np.ndarray:
        """(n, 3) points on the ground under xy (n, 2) [m]."""
        return np.array([[x, y, self.ground(x, y)] for x, y in xy])

    def _joints(self, com: np.ndarray, feet: np.ndarray) -> np.ndarray:
        """(12,) joint angles [rad] for the COM reference com (3,) and soles feet (2, 3) world [m]."""
        geo, q, rots = self.geo, np.empty(12), np.empty((2, 3, 3))
        soles_b = feet - (com - self.com_offset)
        exact = legs_closed_form(soles_b, self.yaw_rel, self.sole_rot, self.ankle_offset, geo.hip_pos_b,
                                 geo.thigh_length, geo.shank_length, geo.ankle_height, q, rots)
        for leg in range(2):
            if not exact[leg]:  # out of reach: the damped-least-squares best fit
                q[6 * leg:6 * leg + 6] = leg_ik_dls(soles_b[leg], rots[leg], geo, leg, q[6 * leg:6 * leg + 6])
        return q


@njit(cache=True)
def feet_at(t_s, start_s, step_s, double_support_s, support, footholds, step_height, stance, feet):
    """Which feet stand, stance (2,) bool, and where the soles are, feet (2, 3) world [m], at t_s [s]
    in the footstep plan (task.footsteps: step k begins at start_s + k·step_s [s] with a double
    support of double_support_s [s]; support (n,) its support foot; footholds (n + 1, 2, 3) world
    [m] both feet before step k and after the last): standing on both before and after the plan and
    in double support; in single support the other foot on biped_swing's trajectory with apex
    step_height [m]."""
    n = support.shape[0]
    stance[:] = True
    k = int((t_s - start_s) // step_s) if t_s >= start_s else -1
    if k < 0 or k >= n:
        feet[:] = footholds[0 if k < 0 else n]
        return
    feet[:] = footholds[k]
    single_s = t_s - start_s - k * step_s - double_support_s
    if single_s >= 0.0:
        swing = 1 - support[k]
        stance[swing] = False
        swing_position(footholds[k, swing], footholds[k + 1, swing], single_s / (step_s - double_support_s),
                       step_height, feet[swing])


@njit(cache=True)
def sole_rotation(yaw_rad, ground_rot, pitch_rad, roll_rad):
    """(3, 3) sole rotation Rz(yaw) R_ground Ry(pitch) Rx(roll), torso frame; ground_rot (3, 3)."""
    return matmul3(matmul3(rot_z(yaw_rad), ground_rot), matmul3(rot_y(pitch_rad), rot_x(roll_rad)))


@njit(cache=True)
def legs_closed_form(soles_b, yaw_rel, ground_rot, ankle_offset, hip_pos_b, a, b, ankle_height, q, rots):
    """Both legs' closed-form IK into q (12,) [rad] and their sole rotations into rots (2, 3, 3):
    soles_b (2, 3) torso frame [m], yaw_rel (2,) [rad], ground_rot (3, 3), ankle_offset (2, 2)
    pitch, roll [rad], hip_pos_b (2, 3) [m], thigh a, shank b, ankle height [m]. Returns (2,) exact."""
    exact = np.empty(2, dtype=np.bool_)
    for leg in range(2):
        rots[leg] = sole_rotation(yaw_rel[leg], ground_rot, ankle_offset[leg, 0], ankle_offset[leg, 1])
        exact[leg] = closed_form_ik(soles_b[leg], rots[leg], hip_pos_b[leg], a, b, ankle_height, q[6 * leg:6 * leg + 6])
    return exact


@njit(cache=True)
def corrected_preview(K, f, A, B, C, cart, future, com_xy, com_vel_xy, com_height, omega, capture_gain):
    """Steps 1-2 of the module docstring: the preview step on the ZMP reference future (N, 2) [m]
    shifted by k_ξ (ξ_meas − ξ_ref), for the cart state (2, 3), measured COM com_xy (2,) [m] and its
    velocity (2,) [m/s]; gains K, f, A, B, C as zmp_preview.PreviewGains. Returns the new state
    (2, 3) and the corrected ZMP command of the current state (2,) [m]."""
    xi_err = capture_point(com_xy, com_vel_xy, com_height) - (cart[:, 0] + cart[:, 1] / omega)  # ξ_meas − ξ_ref
    shift = capture_gain * xi_err
    zmp_cmd = np.empty(2)
    for axis in range(2):
        zmp_cmd[axis] = cart[axis, 0] * C[0] + cart[axis, 1] * C[1] + cart[axis, 2] * C[2] + shift[axis]
    return preview_kernel(K, f, A, B, cart, future + shift), zmp_cmd


@njit(cache=True)
def hold_heading_and_ankles(stance, torso_yaw, zmp_cmd, zmp_meas, feet, half_size, ankle_gain, leak_s, dt, yaw_rel,
                            ankle_offset):
    """Steps 3-4 of the module docstring, in place. Heading hold: the swing sole's yaw relative to the
    torso, yaw_rel (2,) [rad], turns to −ψ_measured (world yaw 0), a stance sole's returns to 0 (which
    turns the torso back), both first-order with YAW_TAU_S. Ankle strategy (zmp_meas (2,) finite and
    ankle_gain > 0), in single support: the stance leg's ankle_offset (2, 2) (pitch, roll) [rad]
    follows θ̇ = k_a (e_x, −e_y) − θ/T_leak within ±ANKLE_OFFSET_LIMIT, e = p_target − zmp_meas [m] with
    p_target the ZMP command clamped into the stance sole (feet (2, 3) world [m], half_size (2,) [m])
    less SOLE_MARGIN_M: the sole cannot take a ZMP beyond its edge, and chasing one there rolls the
    foot. In double support and in swing the offsets decay ×0.9 per tick."""
    rate = min(1.0, dt / YAW_TAU_S)
    for leg in range(2):
        target = 0.0 if stance[leg] else -torso_yaw
        yaw_rel[leg] += rate * (target - yaw_rel[leg])
    if not (np.isfinite(zmp_meas[0]) and np.isfinite(zmp_meas[1])) or ankle_gain <= 0:
        return
    single = stance[0] != stance[1]
    keep = max(0.0, 1.0 - dt / leak_s)
    for leg in range(2):
        if stance[leg] and single:
            for axis in range(2):
                reach = half_size[axis] - SOLE_MARGIN_M  # the ZMP the sole can take, with a margin
                target = min(max(zmp_cmd[axis], feet[leg, axis] - reach), feet[leg, axis] + reach)
                ankle_rate = ankle_gain * (target - zmp_meas[axis]) * (1.0 if axis == 0 else -1.0)
                ankle_offset[leg, axis] = min(max(keep * ankle_offset[leg, axis] + dt * ankle_rate, -ANKLE_OFFSET_LIMIT),
                                              ANKLE_OFFSET_LIMIT)
        else:
            for axis in range(2):
                ankle_offset[leg, axis] *= 0.9
