"""Start-up calibration at rest (seed 003 §6.7): average the gyro and the accelerometer.

At rest the gyro reads its bias (plus zero-mean noise), so the mean is the bias estimate, with a
standard error σ_g/√n per axis. The accelerometer reads the specific force of gravity alone,
f = Rᵀ(0, 0, g) = g·(−sin θ, sin φ cos θ, cos φ cos θ) for R = Rz(ψ)Ry(θ)Rx(φ), hence

    roll φ = atan2(f_y, f_z),   pitch θ = atan2(−f_x, √(f_y² + f_z²)),   |f| = g

of the IMU frame. Yaw ψ is unobservable: gravity does not change under rotations about the
vertical, so the estimator must start from yaw = 0 (or another reference). An accelerometer bias b
tilts the estimate by about b/g rad; a mounting error gives the IMU's roll/pitch, not the trunk's.
Earth rotation (7.3e-5 rad/s) is not modelled, so it does not enter the bias.
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class CalibrationResult:
    """gyro_bias_b: (3,) mean gyro at rest, IMU frame [rad/s]; roll_rad, pitch_rad: the IMU's
    initial attitude from gravity (ZYX) [rad]; gravity_m_s2: |mean accelerometer| [m/s²];
    n_samples: samples averaged."""

    gyro_bias_b: np.ndarray
    roll_rad: float
    pitch_rad: float
    gravity_m_s2: float
    n_samples: int


class Calibration:
    """Accumulates IMU samples taken at rest until ``duration_s`` worth (at ``rate_hz``) is in.

    Feed each new IMU sample once (a held sample fed again counts again)."""

    def __init__(self, duration_s: float, rate_hz: float):
        self.n_needed = max(1, round(duration_s * rate_hz))
        self.n_samples = 0
        self._gyro_sum = np.zeros(3)
        self._accel_sum = np.zeros(3)

    @property
    def done(self) -> bool:
        return self.n_samples >= self.n_needed

    def add(self, gyro_b: np.ndarray, accel_b: np.ndarray) -> bool:
        """Add one sample: gyro_b (3,) [rad/s], accel_b (3,) [m/s²], IMU frame. Returns ``done``;
        samples after that are ignored."""
        if not self.done:
            self._gyro_sum += gyro_b
            self._accel_sum += accel_b
            self.n_samples += 1
        return self.done

    def result(self) -> CalibrationResult:
        """Bias, roll, pitch and gravity from the samples so far (at least one)."""
        if self.n_samples == 0:
            raise RuntimeError("calibration has no samples yet")
        fx, fy, fz = (self._accel_sum / self.n_samples).tolist()
        return CalibrationResult(
            gyro_bias_b=self._gyro_sum / self.n_samples,
            roll_rad=math.atan2(fy, fz),
            pitch_rad=math.atan2(-fx, math.hypot(fy, fz)),
            gravity_m_s2=math.sqrt(fx * fx + fy * fy + fz * fz),
            n_samples=self.n_samples,
        )
