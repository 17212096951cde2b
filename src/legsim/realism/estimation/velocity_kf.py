"""Trunk position and velocity from the IMU and leg kinematics: a linear Kalman filter in the style
of the MIT Cheetah 3 state estimator (Bledt et al. 2018).

State x (6 + 3 n_feet,), world frame of the attitude estimate: trunk position p (0:3) [m], trunk
velocity v (3:6) [m/s], foot centres p_i (6:) [m] (the layout's feet: FL, FR, RL, RR on the
quadruped; the biped's sole centres L, R, whose flat feet do not roll: foot radius 0).

Process, with the attitude R taken as known and the specific force f as input:
    a = R f + g,  p ← p + v dt + a dt²/2,  v ← v + a dt,  p_i ← p_i + v_ci dt (stance) or p_i (swing)
    Q = diag(σp² dt, σa² dt, σ_foot² dt) with σ_foot the stance (slip) or swing density.
Measurements per leg i, from the foot centre r_i (trunk frame, relative to the trunk centre) and
its velocity ṙ_i (both from leg kinematics), with ω the bias-corrected body rate:
    p_i − p = R r_i                          (every leg; swing legs with inflated noise)
    v = v_ci − R(ṙ_i + ω × r_i)              (stance legs: the foot centre moves at v_ci)
    p_i,z = foot radius                      (stance legs, optional: flat ground at z = 0)
v_ci is the velocity of the centre of a spherical foot of radius ρ rolling without slip on flat
ground, v_ci = (R ω_shank) × ρ e_z, with the shank rate ω_shank = ω + q̇_abad e_x +
(q̇_hip + q̇_knee)(0, cos q_abad, sin q_abad) and q̇ the difference of the encoder angles over
one update. Without it the estimate is low by ρ·ψ̇ (≈ 7 % at 0.5 m/s for ρ = 2 cm).

Implementation: the measurement noise is diagonal, so the up to 7 n_feet scalar measurements are
processed one after the other (exactly the batch update, O(n²) each instead of a batch
inversion); each H row has one or two non-zeros. One numba kernel per update, ~5 µs.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.core.constants import GRAVITY


class KfParams(NamedTuple):
    """The filter's constants (VelocityKF.__init__): dt [s]; per-step process variances var_p
    [m²] (trunk position), var_v [m²/s²] (velocity), var_foot_stance, var_foot_swing [m²];
    measurement variances var_pos, var_pos_swing [m²] (foot position, stance and swing legs),
    var_vel [m²/s²] (stance foot velocity), var_height [m²] (contact height, used when
    use_height); radius [m] the foot radius; rolling: model the rolling foot."""

    dt: float
    var_p: float
    var_v: float
    var_foot_stance: float
    var_foot_swing: float
    var_pos: float
    var_pos_swing: float
    var_vel: float
    var_height: float
    use_height: bool
    radius: float
    rolling: bool


class KfInputs(NamedTuple):
    """One update's inputs (VelocityKF.update): quat (4,) attitude estimate, angvel_b (3,)
    bias-corrected rate [rad/s], accel_b (3,) specific force [m/s²], foot_pos_b, foot_vel_b (n_feet, 3)
    [m], [m/s], stance (n_feet,) bool, q_rad (n_joints,) encoder angles [rad]."""

    quat: np.ndarray
    angvel_b: np.ndarray
    accel_b: np.ndarray
    foot_pos_b: np.ndarray
    foot_vel_b: np.ndarray
    stance: np.ndarray
    q_rad: np.ndarray


@njit(cache=True)
def _rotation(quat, rot):
    """rot (3, 3) ← R(quat), quat (w, x, y, z) world←trunk."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    rot[0, 0], rot[0, 1], rot[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    rot[1, 0], rot[1, 1], rot[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    rot[2, 0], rot[2, 1], rot[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)


@njit(cache=True)
def _scalar_update(x, cov, pht, a, b, y, var):
    """One scalar measurement y = x[a] − x[b] (b < 0: y = x[a]) with noise variance var."""
    n = x.size
    for i in range(n):
        pht[i] = cov[i, a] - cov[i, b] if b >= 0 else cov[i, a]
    s = pht[a] - pht[b] + var if b >= 0 else pht[a] + var
    innov = y - (x[a] - x[b] if b >= 0 else x[a])
    k_innov = innov / s
    for i in range(n):
        x[i] += pht[i] * k_innov
    for i in range(n):
        ps = pht[i] / s
        for j in range(n):
            cov[i, j] -= ps * pht[j]


@njit(cache=True)
def _rolling_velocity(rot, angvel_b, q_rad, q_prev, dt, radius, vel_w):
    """vel_w (4, 3) ← centre velocities of rolling spherical feet of the quadruped's abad-hip-knee
    legs, world [m/s]."""
    for i in range(vel_w.shape[0]):
        qa = q_rad[3 * i]
        rate_a = (qa - q_prev[3 * i]) / dt
        rate_hk = (q_rad[3 * i + 1] + q_rad[3 * i + 2] - q_prev[3 * i + 1] - q_prev[3 * i + 2]) / dt
        wb0 = angvel_b[0] + rate_a
        wb1 = angvel_b[1] + rate_hk * math.cos(qa)
        wb2 = angvel_b[2] + rate_hk * math.sin(qa)
        wx = rot[0, 0] * wb0 + rot[0, 1] * wb1 + rot[0, 2] * wb2
        wy = rot[1, 0] * wb0 + rot[1, 1] * wb1 + rot[1, 2] * wb2
        vel_w[i, 0], vel_w[i, 1], vel_w[i, 2] = wy * radius, -wx * radius, 0.0  # ω × (ρ e_z)


@njit(cache=True)
def _predict(x, cov, rot, accel_b, stance, foot_vel_w, params):
    """x ← A x + B u (u = R f + g; stance feet move at foot_vel_w), cov ← A cov Aᵀ + Q (KfParams)."""
    dt = params.dt
    for k in range(3):
        a = rot[k, 0] * accel_b[0] + rot[k, 1] * accel_b[1] + rot[k, 2] * accel_b[2] - (GRAVITY if k == 2 else 0.0)
        x[k] += x[3 + k] * dt + 0.5 * a * dt * dt
        x[3 + k] += a * dt
    for i in range(stance.shape[0]):
        if stance[i]:
            for k in range(3):
                x[6 + 3 * i + k] += foot_vel_w[i, k] * dt
    n = x.size
    for k in range(3):  # cov ← A cov Aᵀ with A = I + dt·(p ← v)
        for j in range(n):
            cov[k, j] += dt * cov[3 + k, j]
    for k in range(3):
        for j in range(n):
            cov[j, k] += dt * cov[j, 3 + k]
    for k in range(3):
        cov[k, k] += params.var_p
        cov[3 + k, 3 + k] += params.var_v
    for i in range(stance.shape[0]):
        var = params.var_foot_stance if stance[i] else params.var_foot_swing
        for k in range(3):
            cov[6 + 3 * i + k, 6 + 3 * i + k] += var


@njit(cache=True)
def _correct(x, cov, rot, inputs, foot_vel_w, params, pht):
    """The scalar measurements of each leg (module docstring), one after the other (KfInputs,
    KfParams)."""
    angvel_b, foot_pos_b, foot_vel_b, stance = inputs.angvel_b, inputs.foot_pos_b, inputs.foot_vel_b, inputs.stance
    for i in range(stance.shape[0]):
        r0, r1, r2 = foot_pos_b[i, 0], foot_pos_b[i, 1], foot_pos_b[i, 2]
        var_pos = params.var_pos if stance[i] else params.var_pos_swing
        for k in range(3):
            y = rot[k, 0] * r0 + rot[k, 1] * r1 + rot[k, 2] * r2
            _scalar_update(x, cov, pht, 6 + 3 * i + k, k, y, var_pos)
        if not stance[i]:
            continue
        # ṙ + ω × r, trunk frame
        d0 = foot_vel_b[i, 0] + angvel_b[1] * r2 - angvel_b[2] * r1
        d1 = foot_vel_b[i, 1] + angvel_b[2] * r0 - angvel_b[0] * r2
        d2 = foot_vel_b[i, 2] + angvel_b[0] * r1 - angvel_b[1] * r0
        for k in range(3):
            y = foot_vel_w[i, k] - (rot[k, 0] * d0 + rot[k, 1] * d1 + rot[k, 2] * d2)
            _scalar_update(x, cov, pht, 3 + k, -1, y, params.var_vel)
        if params.use_height:
            _scalar_update(x, cov, pht, 6 + 3 * i + 2, -1, params.radius, params.var_height)


def state_size(n_feet: int, n_joints: int) -> int:
    """Length of the state buffer: x (n) | cov (n, n) | accel_w (3) | vel_prev (3) | q_prev (n_joints)
    | foot_vel_w (n_feet, 3) | rot (3, 3) | pht (n) (scratch), n = 6 + 3 n_feet."""
    n = 6 + 3 * n_feet
    return n + n * n + 3 + 3 + n_joints + 3 * n_feet + 9 + n


@njit(cache=True)
def state_views(state, n_feet, n_joints):
    """x (n,), cov (n, n), accel_w (3,), vel_prev (3,), q_prev (n_joints,), foot_vel_w (n_feet, 3),
    rot (3, 3), pht (n,) of the state buffer (state_size), n = 6 + 3 n_feet."""
    n = 6 + 3 * n_feet
    at = n + n * n
    q_at = at + 6
    feet_at = q_at + n_joints
    rot_at = feet_at + 3 * n_feet
    return (state[0:n], state[n:at].reshape(n, n), state[at:at + 3], state[at + 3:at + 6], state[q_at:feet_at],
            state[feet_at:rot_at].reshape(n_feet, 3), state[rot_at:rot_at + 9].reshape(3, 3),
            state[rot_at + 9:rot_at + 9 + n])


@njit(cache=True)
def kf_step(state, params, inputs):
    """One predict + correct (module docstring) of the state buffer with KfParams params and
    KfInputs inputs; accel_w ← (v⁺ − v⁺_previous)/dt, the trunk acceleration estimate."""
    x, cov, accel_w, vel_prev, q_prev, foot_vel_w, rot, pht = state_views(
        state, inputs.stance.shape[0], inputs.q_rad.shape[0])
    dt = params.dt
    _rotation(inputs.quat, rot)
    if params.rolling:
        _rolling_velocity(rot, inputs.angvel_b, inputs.q_rad, q_prev, dt, params.radius, foot_vel_w)
    q_prev[:] = inputs.q_rad
    _predict(x, cov, rot, inputs.accel_b, inputs.stance, foot_vel_w, params)
    _correct(x, cov, rot, inputs, foot_vel_w, params, pht)
    n = x.size
    for i in range(n):  # keep cov symmetric against round-off of the sequential updates
        for j in range(i + 1, n):
            m = 0.5 * (cov[i, j] + cov[j, i])
            cov[i, j], cov[j, i] = m, m
    for k in range(3):
        accel_w[k] = (x[3 + k] - vel_prev[k]) / dt
        vel_prev[k] = x[3 + k]


class VelocityKF:
    """The (6 + 3 n_feet)-state leg-kinematics/IMU Kalman filter (module docstring).

    Densities (white, one-sided) and standard deviations, SI: pos_density [m/√s] on p;
    accel_density [m/s²/√Hz] on v (accelerometer noise and the attitude error's gravity leak);
    foot_stance_density, foot_swing_density [m/√s] on stance (slip) and swing feet;
    foot_pos_std [m] (kinematics), swing_pos_factor [-] (its inflation for swing legs);
    foot_vel_std [m/s]; height_std [m] (None: no contact-height pseudo-measurement);
    foot_radius [m] (0: no rolling); rolling: model the rolling foot; dt_s [s];
    initial_std: (3,) p [m], v [m/s], feet [m] standard deviations at reset; n_feet, n_joints: the
    robot's (4, 12 on the quadruped).

    state: the state_size buffer; views x (n,), cov (n, n), accel_w (3,) trunk acceleration
    estimate [m/s²] (world).
    """

    def __init__(self, pos_density, accel_density, foot_stance_density, foot_swing_density, foot_pos_std,
                 swing_pos_factor, foot_vel_std, height_std, foot_radius, rolling: bool, initial_std, dt_s,
                 n_feet: int = 4, n_joints: int = 12):
        self.params = KfParams(
            float(dt_s), float(pos_density**2 * dt_s), float(accel_density**2 * dt_s),
            float(foot_stance_density**2 * dt_s), float(foot_swing_density**2 * dt_s), float(foot_pos_std**2),
            float((foot_pos_std * swing_pos_factor) ** 2), float(foot_vel_std**2),
            1.0 if height_std is None else float(height_std**2), height_std is not None, float(foot_radius),
            bool(rolling and foot_radius > 0),
        )
        self.n_feet, self.n_joints = n_feet, n_joints
        self.initial_var = np.repeat(np.asarray(initial_std, dtype=float) ** 2, [3, 3, 3 * n_feet])
        self.state = np.zeros(state_size(n_feet, n_joints))
        self.x, self.cov, self.accel_w, *_ = state_views(self.state, n_feet, n_joints)

    def reset(self, quat: np.ndarray, foot_pos_b: np.ndarray, q_rad: np.ndarray,
              start_xy: tuple[float, float] = (0.0, 0.0)) -> None:
        """Start at rest with all feet on the ground (z = foot radius), trunk above start_xy [m]
        (the planner's frame: where the run put it): quat (4,) attitude; foot_pos_b (n_feet, 3)
        [m]; q_rad (n_joints,) encoder angles [rad]."""
        self.state[:] = 0.0
        x, cov, _, _, q_prev, _, rot, _ = state_views(self.state, self.n_feet, self.n_joints)
        _rotation(np.asarray(quat, dtype=float), rot)
        feet_rel_w = foot_pos_b @ rot.T
        x[0], x[1] = start_xy
        x[2] = self.params.radius - feet_rel_w[:, 2].mean()
        x[6:] = (x[:3] + feet_rel_w).reshape(-1)
        cov[:, :] = np.diag(self.initial_var)
        q_prev[:] = q_rad

    def update(self, quat, angvel_b, accel_b, foot_pos_b, foot_vel_b, stance, q_rad) -> None:
        """quat (4,) attitude estimate; angvel_b (3,) bias-corrected rate [rad/s]; accel_b (3,)
        specific force [m/s²]; foot_pos_b, foot_vel_b (n_feet, 3) [m], [m/s]; stance (n_feet,) bool;
        q_rad (n_joints,) encoder angles [rad]."""
        kf_step(self.state, self.params, KfInputs(quat, angvel_b, accel_b, foot_pos_b, foot_vel_b, stance, q_rad))
