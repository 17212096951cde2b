"""Trunk attitude from the IMU: a complementary filter and an error-state EKF.

Both keep the orientation as a unit quaternion q (w, x, y, z), world←trunk, and split an update in
two, so that the velocity Kalman filter can run between them (estimator.py):

* predict(gyro_b): integrate the bias-corrected body rate ω = gyro − b over dt,
  q ← q ⊗ exp(ω dt);
* correct(accel_b, accel_w): tilt correction from the gravity direction measured by the
  accelerometer, (f − R̂ᵀ a_w)/g, where f = Rᵀ(a − g) is the specific force [m/s²] and a_w the
  trunk acceleration estimate in the world frame (zeros: the plain accelerometer, f = −Rᵀ g at
  rest), against the estimated up vector û = R̂ᵀ e_z.

Yaw is not observable from gravity (no magnetometer): it is the integral of the gyro from the yaw
of ``reset`` (0), and the world frame of the estimate turns with its drift.

Error convention: R_true = R̂ exp([δθ×]) (δθ in the trunk frame); with the "up" vector in the
trunk frame u = Rᵀ e_z, u_true ≈ û + û × δθ.

The filter state lives in one float64 buffer ``state`` (layout below; the classes expose named
views of it) and the parameters in ``params``, so that a compiled kernel takes few arguments
(numba's call overhead is ~0.17 µs per array argument).
"""

import math

from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.core.constants import GRAVITY
from legsim.core.linalg3 import inverse3
from legsim.core.rotations import quat_to_rpy

COMPLEMENTARY, EKF = 0, 1  # AttitudeParams.kind (estimation.estimator "complementary" / "ekf")
STATE_SIZE = 49  # quat 0:4, bias 4:7, angvel 7:10, rpy 10:13, cov (6, 6) 13:49 (EKF only)


class AttitudeParams(NamedTuple):
    """An attitude filter's constants: kind (COMPLEMENTARY or EKF), dt [s]; complementary: gain_dt
    = dt/τ, reject_m_s2 [m/s²]; EKF: gyro_var_dt σg² dt, bias_var_dt σb² dt, base_var σ0²
    [rad²], adaptive_gain k (the other kind's fields are 0)."""

    kind: int
    dt: float
    gain_dt: float = 0.0
    reject_m_s2: float = 0.0
    gyro_var_dt: float = 0.0
    bias_var_dt: float = 0.0
    base_var: float = 0.0
    adaptive_gain: float = 0.0


@njit(cache=True)
def state_views(state):
    """quat (4,), bias (3,) [rad/s], angvel (3,) [rad/s], rpy (3,) [rad], cov (6, 6) of state."""
    return state[0:4], state[4:7], state[7:10], state[10:13], state[13:49].reshape(6, 6)


def quat_from_roll_pitch(roll_rad: float, pitch_rad: float) -> np.ndarray:
    """(4,) (w, x, y, z) of the ZYX angles (roll, pitch, yaw = 0) [rad]."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    return np.array([cr * cp, sr * cp, cr * sp, -sr * sp])


@njit(cache=True)
def _rotate_by(quat, vx, vy, vz):
    """quat ← quat ⊗ exp(v) for a rotation vector v (trunk frame) [rad], renormalised."""
    angle = math.sqrt(vx * vx + vy * vy + vz * vz)
    if angle < 1e-12:
        c, s = 1.0, 0.5
    else:
        c, s = math.cos(0.5 * angle), math.sin(0.5 * angle) / angle
    dw, dx, dy, dz = c, s * vx, s * vy, s * vz
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    nw = w * dw - x * dx - y * dy - z * dz
    nx = w * dx + x * dw + y * dz - z * dy
    ny = w * dy - x * dz + y * dw + z * dx
    nz = w * dz + x * dy - y * dx + z * dw
    norm = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    quat[0], quat[1], quat[2], quat[3] = nw / norm, nx / norm, ny / norm, nz / norm


@njit(cache=True)
def _gravity_direction(quat, accel_b, accel_w, up_est, up_meas):
    """Fill up_est = R̂ᵀ e_z and up_meas = (f − R̂ᵀ a_w)/g (trunk frame); returns the vertical
    deviation (f − R̂ᵀ a_w)·û − g [m/s²] that flags a vertically accelerating trunk.

    Both are linear in the acceleration error c: normalising by |f − R̂ᵀ a_w|, or testing
    |f − R̂ᵀ a_w| − g ≈ c_z + |c_h|²/2g, would turn the correlated horizontal and vertical noise of
    a trot (and of leg odometry) into a tilt bias, E[c_x/(g + c_z)] ≠ 0 and E[c_x w(c)] ≠ 0."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    r10, r11, r12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    up_est[0], up_est[1], up_est[2] = r20, r21, r22
    ax, ay, az = accel_w[0], accel_w[1], accel_w[2]
    gx = accel_b[0] - (r00 * ax + r10 * ay + r20 * az)
    gy = accel_b[1] - (r01 * ax + r11 * ay + r21 * az)
    gz = accel_b[2] - (r02 * ax + r12 * ay + r22 * az)
    up_meas[0], up_meas[1], up_meas[2] = gx / GRAVITY, gy / GRAVITY, gz / GRAVITY
    return gx * r20 + gy * r21 + gz * r22 - GRAVITY


@njit(cache=True)
def attitude_predict(params, state, gyro_b):
    """Integrate gyro_b (3,) [rad/s] over params.dt (AttitudeParams): angvel = gyro − bias,
    quat ← quat ⊗ exp(angvel dt); for the EKF also cov ← F cov Fᵀ + Q (see _ekf_propagate)."""
    quat, bias, angvel, rpy, cov = state_views(state)
    dt = params.dt
    for i in range(3):
        angvel[i] = gyro_b[i] - bias[i]
    _rotate_by(quat, angvel[0] * dt, angvel[1] * dt, angvel[2] * dt)
    rpy[:] = quat_to_rpy(quat)
    if params.kind == EKF:
        _ekf_propagate(cov, angvel, dt, params.gyro_var_dt, params.bias_var_dt)


@njit(cache=True)
def attitude_correct(params, state, accel_b, accel_w):
    """Tilt correction from accel_b (3,) [m/s²] less accel_w (3,) world [m/s²] (AttitudeParams)."""
    quat, bias, angvel, rpy, cov = state_views(state)
    up = np.empty(6)
    up_est, up_meas = up[0:3], up[3:6]
    deviation = _gravity_direction(quat, accel_b, accel_w, up_est, up_meas)
    if params.kind == COMPLEMENTARY:
        _complementary_step(quat, up_est, up_meas, deviation, params.gain_dt, params.reject_m_s2)
    else:
        _ekf_update(quat, bias, cov, up_est, up_meas, deviation, params.base_var, params.adaptive_gain)
    rpy[:] = quat_to_rpy(quat)


@njit(cache=True)
def _complementary_step(quat, up_est, up_meas, deviation, gain_dt, reject_m_s2):
    """Rotate by gain·dt·(u_meas × û) unless |deviation| > reject."""
    if abs(deviation) > reject_m_s2:
        return
    ex = gain_dt * (up_meas[1] * up_est[2] - up_meas[2] * up_est[1])
    ey = gain_dt * (up_meas[2] * up_est[0] - up_meas[0] * up_est[2])
    ez = gain_dt * (up_meas[0] * up_est[1] - up_meas[1] * up_est[0])
    _rotate_by(quat, ex, ey, ez)


@njit(cache=True)
def _ekf_propagate(cov, angvel, dt, gyro_var_dt, bias_var_dt):
    """cov ← F cov Fᵀ + Q, F = [[Φ, −I dt], [0, I]], Φ = exp(−[ω dt ×]) (Rodrigues),
    Q = diag(σg² dt I, σb² dt I)."""
    wx, wy, wz = angvel[0] * dt, angvel[1] * dt, angvel[2] * dt
    angle = math.sqrt(wx * wx + wy * wy + wz * wz)
    a = math.sin(angle) / angle if angle > 1e-9 else 1.0
    b = (1 - math.cos(angle)) / (angle * angle) if angle > 1e-9 else 0.5
    f = np.eye(6)
    sk = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
    for i in range(3):
        for j in range(3):
            sk2 = sk[i, 0] * sk[0, j] + sk[i, 1] * sk[1, j] + sk[i, 2] * sk[2, j]
            f[i, j] += -a * sk[i, j] + b * sk2
        f[i, 3 + i] = -dt
    fp = np.zeros((6, 6))
    for i in range(6):
        for k in range(6):
            if f[i, k] != 0.0:
                for j in range(6):
                    fp[i, j] += f[i, k] * cov[k, j]
    for i in range(6):
        for j in range(6):
            acc = 0.0
            for k in range(6):
                acc += fp[i, k] * f[j, k]
            cov[i, j] = acc
    for i in range(3):
        cov[i, i] += gyro_var_dt
        cov[3 + i, 3 + i] += bias_var_dt




@njit(cache=True)
def _ekf_update(quat, bias, cov, up_est, up_meas, deviation, base_var, adaptive_gain):
    """z = u_meas against û, H = [[û×], 0], noise σ² = σ0² + (k·deviation/g)² per axis;
    K = P Hᵀ S⁻¹, P ← P − K S Kᵀ (symmetrised), error injected into quat and bias."""
    rel = adaptive_gain * deviation / GRAVITY
    var = base_var + rel * rel
    ux, uy, uz = up_est[0], up_est[1], up_est[2]
    u = np.array([[0.0, -uz, uy], [uz, 0.0, -ux], [-uy, ux, 0.0]])  # H = [u, 0]
    pht = np.zeros((6, 3))
    for i in range(6):
        for j in range(3):
            pht[i, j] = cov[i, 0] * u[j, 0] + cov[i, 1] * u[j, 1] + cov[i, 2] * u[j, 2]
    s = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            s[i, j] = u[i, 0] * pht[0, j] + u[i, 1] * pht[1, j] + u[i, 2] * pht[2, j] + (var if i == j else 0.0)
    s_inv = np.empty((3, 3))
    inverse3(s, s_inv)
    gain = np.zeros((6, 3))
    dx = np.zeros(6)
    for i in range(6):
        for j in range(3):
            gain[i, j] = pht[i, 0] * s_inv[0, j] + pht[i, 1] * s_inv[1, j] + pht[i, 2] * s_inv[2, j]
            dx[i] += gain[i, j] * (up_meas[j] - up_est[j])
    _rotate_by(quat, dx[0], dx[1], dx[2])
    for i in range(3):
        bias[i] += dx[3 + i]
    for i in range(6):  # P ← P − K (P Hᵀ)ᵀ
        for j in range(i, 6):
            m = cov[i, j] - (gain[i, 0] * pht[j, 0] + gain[i, 1] * pht[j, 1] + gain[i, 2] * pht[j, 2])
            cov[i, j], cov[j, i] = m, m


class _AttitudeFilter:
    """Shared state handling: state (49,) buffer and its views quat (4,), gyro_bias_b (3,)
    [rad/s], angvel_b (3,) bias-corrected rate [rad/s], rpy (3,) [rad], cov (6, 6); params
    (AttitudeParams, its kind set by the subclass)."""

    def __init__(self, params: AttitudeParams):
        self.params = params
        self.state = np.zeros(STATE_SIZE)
        self.quat, self.gyro_bias_b, self.angvel_b, self.rpy, self.cov = state_views(self.state)
        self.quat[0] = 1.0

    def reset(self, gyro_bias_b: np.ndarray, roll_rad: float, pitch_rad: float) -> None:
        """Start from the calibration: gyro bias (3,) [rad/s], roll and pitch [rad], yaw 0."""
        self.state[:] = 0.0
        self.quat[:] = quat_from_roll_pitch(roll_rad, pitch_rad)
        self.gyro_bias_b[:] = gyro_bias_b
        self.rpy[:] = quat_to_rpy(self.quat)

    def predict(self, gyro_b: np.ndarray) -> None:
        """Integrate gyro_b (3,) [rad/s] over one period."""
        attitude_predict(self.params, self.state, gyro_b)

    def correct(self, accel_b: np.ndarray, accel_w: np.ndarray) -> None:
        """Tilt correction from accel_b (3,) specific force [m/s²] less the trunk acceleration
        accel_w (3,) world [m/s²]."""
        attitude_correct(self.params, self.state, accel_b, accel_w)


class ComplementaryFilter(_AttitudeFilter):
    """Gyro integration with an accelerometer tilt correction of crossover time constant τ.

    The correction is Mahony's proportional term: the estimate is turned by (dt/τ)·(u_meas × û)
    each period, which for small angles gives θ̇ = ω_err − θ_h/τ (θ = estimate − truth): a
    first-order low-pass of the accelerometer tilt with time constant τ and a high-pass of the
    gyro integral; under a constant uncorrected gyro bias b the steady tilt error is θ = b·τ. The
    correction is skipped when the vertical specific force (f − R̂ᵀ a_w)·û differs from g by more
    than ``reject_m_s2`` (the trunk accelerates vertically).

    time_constant_s: τ [s]; reject_m_s2 [m/s²] (None: never reject); dt_s: update period [s].
    The gyro bias is the calibration's, held.
    """

    def __init__(self, time_constant_s: float, reject_m_s2: float | None, dt_s: float):
        reject = np.inf if reject_m_s2 is None else float(reject_m_s2)
        super().__init__(AttitudeParams(COMPLEMENTARY, float(dt_s), float(dt_s / time_constant_s), reject))


class AttitudeEKF(_AttitudeFilter):
    """Multiplicative (error-state) EKF on the quaternion with an optional gyro bias.

    Error state δx = (δθ (3) [rad], δb (3) [rad/s]); gyro model gyro = ω + b + n_g, ḃ = n_b with
    white densities σg [rad/s/√Hz] (gyro noise density) and σb [rad/s/√s] (bias random walk).
    Measurement: the gravity direction of ``correct`` with noise σ0 [rad] per axis, raised to
    σ² = σ0² + (k·d/g)² when the vertical specific force says the trunk accelerates,
    d = (f − R̂ᵀa_w)·û − g (an acceleration |a| ≥ |d| tilts the measured direction by up to |a|/g).
    Without ``estimate_bias`` the bias keeps the calibration value (its covariance stays 0).
    The yaw variance starts at 0 (yaw is 0 by definition) and grows with σg.
    """

    def __init__(self, gyro_noise_density, bias_random_walk, direction_std_rad, adaptive_gain,
                 initial_tilt_std_rad, initial_bias_std_rad_s, estimate_bias: bool, dt_s: float):
        bias_var_dt = bias_random_walk**2 * dt_s if estimate_bias else 0.0
        super().__init__(AttitudeParams(EKF, float(dt_s), gyro_var_dt=float(gyro_noise_density**2 * dt_s),
                                        bias_var_dt=float(bias_var_dt), base_var=float(direction_std_rad**2),
                                        adaptive_gain=float(adaptive_gain)))
        bias_var = initial_bias_std_rad_s**2 if estimate_bias else 0.0
        self.initial_var = np.array([initial_tilt_std_rad**2] * 2 + [0.0] + [bias_var] * 3)

    def reset(self, gyro_bias_b: np.ndarray, roll_rad: float, pitch_rad: float) -> None:
        super().reset(gyro_bias_b, roll_rad, pitch_rad)
        self.cov[:, :] = np.diag(self.initial_var)
