"""The IMU (3-axis gyro and accelerometer) and the sensor suite the loop calls every step.

Frames: R (from the truth quaternion) maps trunk to world; the IMU is mounted in the trunk rotated
by M = Rz(yaw)·Ry(pitch)·Rx(roll) of ``sensors.imu.misalignment_rpy_rad`` (IMU -> trunk), so a
trunk-frame vector v reads Mᵀv in the IMU frame. The IMU sits at the trunk origin (no lever arm).
Every sample (period T = 1 / imu.rate_hz, held in between), per axis, n ~ N(0, 1) independent:

    gyro  = sat(s_g ⊙ Mᵀω_b + b_g + σ_g n₁ + Σ_k A_k sin(2π f_k t)),   b_g += K √T n₂ after each sample
    accel = sat(s_a ⊙ Mᵀ Rᵀ(a_w − g_w) + b_a + σ_a n₃),   g_w = (0, 0, −9.81) m/s²

with σ = noise density · √(1/T) (so that the Allan deviation of the white part is N/√τ), the
gyro bias starting at ``initial_bias_rad_s`` and the rate random walk K; sat clips to ±range;
the interference tones (t the sample time, zero phase) are the same on all three axes.
The world acceleration a_w is the truth velocity differenced over the IMU period,
(v_w(t) − v_w(t − T)) / T (the mean acceleration over the last period; the first sample assumes
a_w = 0, i.e. it starts at rest). A gyro or accelerometer with ``enabled = false`` has none of
the errors (s = 1, b = σ = K = A = 0, no saturation) but keeps the mounting and the IMU rate;
``imu.enabled = false`` reads the truth in the trunk frame every physics step.
"""

import math

from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.core.config.sensors import ImuConfig, SensorsConfig, period_steps
from legsim.core.constants import GRAVITY
from legsim.core.kernel_args import kernel_call
from legsim.core.measurements import SensorReadings
from legsim.realism.sensors.encoders import Encoders
from legsim.realism.sensors.noise import NormalBlock

# rows of the (8, 3) coefficient array of the kernel
MOUNT = 0  # rows 0-2: Mᵀ, trunk frame -> IMU frame
GYRO_SCALE, ACCEL_SCALE, ACCEL_BIAS = 3, 4, 5  # s_g, s_a [-], b_a [m/s²]
SIGMA = 6  # gyro σ_g [rad/s], accel σ_a [m/s²], bias random-walk step K·√T [rad/s]
LIMIT = 7  # gyro range [rad/s], accel range [m/s²], unused
# rows of the (2, 3) state array
BIAS, V_PREV = 0, 1  # gyro bias b_g [rad/s], truth velocity at the last sample v_w [m/s]


class ImuArrays(NamedTuple):
    """An Imu as its kernel takes it: coef (8, 3) (rows MOUNT..LIMIT), tones (2, m) interference
    frequencies [Hz] and amplitudes [rad/s], state (2, 3) (rows BIAS, V_PREV), out (2, 3) gyro and
    accel readings, inv_period 1/T [1/s] of the sampling period T."""

    coef: np.ndarray
    tones: np.ndarray
    state: np.ndarray
    out: np.ndarray
    inv_period: float


class SampleAt(NamedTuple):
    """When the IMU samples: time_s (1,) [s] and row (1,) the row of its noise block to use
    (buffers the Imu writes before each sample)."""

    time_s: np.ndarray
    row: np.ndarray


def mounting_matrix(rpy_rad) -> np.ndarray:
    """(3, 3) M = Rz(yaw)·Ry(pitch)·Rx(roll) for rpy_rad (3,) [rad]: IMU frame -> trunk frame."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in rpy_rad for f in (math.cos, math.sin))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


class Imu:
    """Gyro and accelerometer sampled together.

    gyro_b: (3,) latest angular rate, IMU frame [rad/s]; accel_b: (3,) latest specific force, IMU
    frame [m/s²] (both updated in place, held between samples); time_s: when sampled [s];
    gyro_bias_b: (3,) the gyro's current true bias [rad/s] (truth, for tests and plots).
    """

    def __init__(self, cfg: ImuConfig, physics_dt: float, rng: np.random.Generator):
        self.physics_dt = physics_dt
        self.period_steps = period_steps(cfg.rate_hz, physics_dt, "1 / sensors.imu.rate_hz") if cfg.enabled else 1
        period_s = self.period_steps * physics_dt
        self.inv_period = 1.0 / period_s
        self.coef = _coefficients(cfg, period_s)
        gyro = cfg.gyro if cfg.enabled and cfg.gyro.enabled else None
        self.tones = np.array([gyro.interference_hz, gyro.interference_amplitude_rad_s]) if gyro else np.zeros((2, 0))
        self.state = np.zeros((2, 3))
        self.state[BIAS] = gyro.initial_bias_rad_s if gyro else 0.0
        self.gyro_bias_b = self.state[BIAS]
        self.noise = NormalBlock(rng, 9)  # columns: gyro white, gyro bias walk, accel white
        self.out = np.zeros((2, 3))
        self.gyro_b, self.accel_b = self.out[0], self.out[1]
        self.arrays = ImuArrays(self.coef, self.tones, self.state, self.out, self.inv_period)
        self._at = SampleAt(np.zeros(1), np.zeros(1, dtype=np.int64))
        self._sample = kernel_call(_sample, self.arrays, self._at, inputs=4)
        self.time_s = 0.0
        self._started = False

    def step(self, k: int, quat: np.ndarray, angvel_b: np.ndarray, linvel_w: np.ndarray) -> bool:
        """Physics step ``k`` with the truth: quat (4,) (w, x, y, z) trunk -> world, angvel_b (3,)
        trunk rates [rad/s], linvel_w (3,) trunk velocity, world [m/s]; True if sampled."""
        if k % self.period_steps:
            return False
        if not self._started:
            self.state[V_PREV] = linvel_w
            self._started = True
        self.time_s = k * self.physics_dt
        self._at.row[0] = self.noise.next_row()
        self._at.time_s[0] = self.time_s
        self._sample(self.noise.values, quat, angvel_b, linvel_w)
        return True


def _coefficients(cfg: ImuConfig, period_s: float) -> np.ndarray:
    """The kernel's (8, 3) coefficient array (rows MOUNT..LIMIT) for an IMU sampled every period_s."""
    coef = np.zeros((8, 3))
    coef[MOUNT:MOUNT + 3] = mounting_matrix(cfg.misalignment_rpy_rad).T if cfg.enabled else np.eye(3)
    coef[GYRO_SCALE] = coef[ACCEL_SCALE] = 1.0
    coef[LIMIT, :2] = np.inf
    root_rate = math.sqrt(1.0 / period_s)
    if cfg.enabled and cfg.gyro.enabled:
        g = cfg.gyro
        coef[GYRO_SCALE] = g.scale_factor
        coef[SIGMA, 0], coef[SIGMA, 2] = g.noise_density * root_rate, g.rate_random_walk * math.sqrt(period_s)
        coef[LIMIT, 0] = g.range_rad_s
    if cfg.enabled and cfg.accel.enabled:
        a = cfg.accel
        coef[ACCEL_SCALE], coef[ACCEL_BIAS] = a.scale_factor, a.bias_m_s2
        coef[SIGMA, 1], coef[LIMIT, 1] = a.noise_density * root_rate, a.range_m_s2
    return coef


@njit(cache=True)
def _sample(imu, at, normals, quat, angvel_b, linvel_w):
    """One IMU sample (ImuArrays imu) at ``at`` (SampleAt) of the truth quat (4,) (w, x, y, z)
    trunk -> world, angvel_b (3,) [rad/s], linvel_w (3,) world [m/s] into imu.out (2, 3) (gyro,
    accel), with the noise row at.row[0] of normals (rows, 9); updates imu.state (bias walk, last
    velocity)."""
    coef, tones, state, out, inv_period = imu
    t_s, row = at.time_s[0], at.row[0]
    tone = 0.0
    for j in range(tones.shape[1]):
        tone += tones[1, j] * math.sin(2.0 * math.pi * tones[0, j] * t_s)
    ax = (linvel_w[0] - state[V_PREV, 0]) * inv_period  # a_w − g_w, world [m/s²]
    ay = (linvel_w[1] - state[V_PREV, 1]) * inv_period
    az = (linvel_w[2] - state[V_PREV, 2]) * inv_period + GRAVITY
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    fx = (1 - 2 * (y * y + z * z)) * ax + 2 * (x * y + w * z) * ay + 2 * (x * z - w * y) * az  # Rᵀ(a_w − g_w)
    fy = 2 * (x * y - w * z) * ax + (1 - 2 * (x * x + z * z)) * ay + 2 * (y * z + w * x) * az
    fz = 2 * (x * z + w * y) * ax + 2 * (y * z - w * x) * ay + (1 - 2 * (x * x + y * y)) * az
    for i in range(3):
        m0, m1, m2 = coef[MOUNT + i, 0], coef[MOUNT + i, 1], coef[MOUNT + i, 2]
        rate = m0 * angvel_b[0] + m1 * angvel_b[1] + m2 * angvel_b[2]
        force = m0 * fx + m1 * fy + m2 * fz
        gyro = coef[GYRO_SCALE, i] * rate + state[BIAS, i] + coef[SIGMA, 0] * normals[row, i] + tone
        accel = coef[ACCEL_SCALE, i] * force + coef[ACCEL_BIAS, i] + coef[SIGMA, 1] * normals[row, 6 + i]
        out[0, i] = min(max(gyro, -coef[LIMIT, 0]), coef[LIMIT, 0])
        out[1, i] = min(max(accel, -coef[LIMIT, 1]), coef[LIMIT, 1])
        state[BIAS, i] += coef[SIGMA, 2] * normals[row, 3 + i]
        state[V_PREV, i] = linvel_w[i]


class SensorSuite:
    """Joint encoders and IMU between the plant's truth and the robot side.

    readings: the preallocated SensorReadings it fills; its arrays are the sensors' own buffers
    (overwritten on the next sample: copy what you keep). time_s is the latest sample of any
    sensor; encoders.time_s and imu.time_s say which sampled when.
    """

    def __init__(self, cfg: SensorsConfig, n_joints: int, physics_dt: float, rng: np.random.Generator):
        encoder_rng, imu_rng = rng.spawn(2)  # independent streams: switching one off leaves the other
        self.physics_dt = physics_dt
        self.encoders = Encoders(cfg.encoder, n_joints, physics_dt, encoder_rng)
        self.imu = Imu(cfg.imu, physics_dt, imu_rng)
        self.readings = SensorReadings(0.0, self.encoders.q_rad, self.imu.gyro_b, self.imu.accel_b)

    def step(self, k: int, q_rad: np.ndarray, quat: np.ndarray, angvel_b: np.ndarray,
             linvel_w: np.ndarray) -> SensorReadings:
        """Physics step k (t = k·physics_dt) with the truth: q_rad (n,) joint angles [rad], quat (4,)
        (w, x, y, z) trunk -> world, angvel_b (3,) trunk rates [rad/s], linvel_w (3,) trunk
        velocity, world [m/s]. Samples the sensors that are due and returns ``readings``."""
        sampled = self.encoders.step(k, q_rad)
        if self.imu.step(k, quat, angvel_b, linvel_w) or sampled:
            self.readings.time_s = k * self.physics_dt
        return self.readings
