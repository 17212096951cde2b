"""The `sensors` config table: joint encoders, the IMU (gyro + accelerometer, mounting, rate) and
the start-up calibration. SI units throughout; every group has `enabled` (false: that group reads
the truth, every physics step, no errors).

Defaults: encoder resolution 14 bit per turn (seed 000 §5.5) and noise 0.01° (seed 003 §6.1); gyro
noise density 0.01 °/s/√Hz (seed 000 §2.3, ADIS16470; Bosch BMI088: 0.014), saturation ±200 °/s
and accelerometer scale factor 1.005 (seed 000 §3.1.5); 120/240 Hz mains pickup (seed 003 §6.1);
IMU mounting error 0.5° (seed 003 §6.7); the rest BMI088/ICM-class datasheet values (see each
field).
"""

import math
from typing import Literal

from pydantic import model_validator

from legsim.core.config.base import Bool, Int, Num, Section, check_multiple, field

PerAxis = Num | tuple[Num, Num, Num]  # one value for x, y, z, or one each
Vector3 = tuple[Num, Num, Num]


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


def _positive_axes(key: str, value: PerAxis) -> None:
    if min(value if isinstance(value, tuple) else (value,)) <= 0:
        raise ValueError(f"{key} must be > 0, got {value}")


class EncoderConfig(Section):
    enabled: Bool = field(True, "-", "quantised, noisy, sampled joint angles; false: the true angles every step")
    rate_hz: Num | None = field(
        None, "Hz", "sample rate (sample and hold); period a multiple of sim.physics_dt; unset: every physics step", gt=0
    )
    resolution_bits: Int = field(
        14, "bit/turn", "resolution: LSB = 2*pi/2^bits (14 bit: 0.022°, seed 000 §5.5)", ge=1, le=32
    )
    noise_std_rad: Num = field(_deg(0.01)[0], "rad", "white noise added before quantising (0.01°, seed 003 §6.1)",
                               ge=0)
    side: Literal["link", "motor"] = field(
        "link", "-", "what the encoders read: the link angle, or the rotor's (joint units; differs with backlash)"
    )


class GyroConfig(Section):
    enabled: Bool = field(True, "-", "gyro errors on; false: a perfect gyro (still mounted and sampled as the IMU)")
    noise_density: Num = field(
        _deg(0.01)[0], "rad/s/sqrt(Hz)", "white rate noise N; per-sample sigma = N*sqrt(imu.rate_hz) (0.01 °/s/√Hz)",
        ge=0,
    )
    rate_random_walk: Num = field(
        4.0e-6, "rad/s/sqrt(s)", "bias random walk K: bias += K*sqrt(T)*N(0,1) per sample (Allan min ~6 °/h at 75 s)",
        ge=0,
    )
    initial_bias_rad_s: Vector3 = field(
        _deg(0.3, -0.2, 0.15), "rad/s", "bias at t = 0: 0.3, -0.2, 0.15 °/s (BMI088 zero-rate offset ±1 °/s)"
    )
    scale_factor: PerAxis = field(1.003, "-", "measured / true rate (BMI088 sensitivity tolerance ±1 %)")
    range_rad_s: Num = field(math.radians(200.0), "rad/s", "saturation ±range (±200 °/s, seed 000 §3.1.5)", gt=0)
    interference_hz: tuple[Num, ...] = field(
        (120.0, 240.0), "Hz", "narrow-band pickup tones (mains harmonics, seed 003 §6.1)"
    )
    interference_amplitude_rad_s: tuple[Num, ...] = field(
        (2.0e-3, 1.0e-3), "rad/s", "amplitude of each tone, the same on x, y, z (0: off)"
    )

    @model_validator(mode="after")
    def _tones(self):
        if len(self.interference_hz) != len(self.interference_amplitude_rad_s):
            raise ValueError(
                f"sensors.imu.gyro.interference_hz ({len(self.interference_hz)} tones) and "
                f"interference_amplitude_rad_s ({len(self.interference_amplitude_rad_s)}) must have the same length"
            )
        if any(f <= 0 for f in self.interference_hz) or any(a < 0 for a in self.interference_amplitude_rad_s):
            raise ValueError("sensors.imu.gyro.interference_hz must be > 0 and the amplitudes >= 0")
        _positive_axes("sensors.imu.gyro.scale_factor", self.scale_factor)
        return self


class AccelConfig(Section):
    enabled: Bool = field(True, "-", "accelerometer errors on; false: perfect (still mounted and sampled as the IMU)")
    noise_density: Num = field(
        1.72e-3, "m/s^2/sqrt(Hz)", "white noise; per-sample sigma = density*sqrt(imu.rate_hz) (BMI088: 175 µg/√Hz)",
        ge=0,
    )
    bias_m_s2: Vector3 = field((0.05, -0.03, 0.08), "m/s^2", "constant bias (BMI088 zero-g offset ±20 mg)")
    scale_factor: PerAxis = field(1.005, "-", "measured / true specific force (seed 000 §3.1.5)")
    range_m_s2: Num = field(16 * 9.80665, "m/s^2", "saturation ±range (±16 g)", gt=0)

    @model_validator(mode="after")
    def _scale(self):
        _positive_axes("sensors.imu.accel.scale_factor", self.scale_factor)
        return self


class ImuConfig(Section):
    enabled: Bool = field(True, "-", "IMU model on; false: true trunk rates and specific force, every physics step")
    rate_hz: Num | None = field(
        None, "Hz", "sample rate (sample and hold); period a multiple of sim.physics_dt; unset: every physics step", gt=0
    )
    misalignment_rpy_rad: Vector3 = field(
        _deg(0.5, 0.0, 0.0), "rad", "IMU mounting error: roll, pitch, yaw (ZYX) in the trunk (0.5°, seed 003 §6.7)"
    )
    gyro: GyroConfig = GyroConfig()
    accel: AccelConfig = AccelConfig()


class CalibrationConfig(Section):
    enabled: Bool = field(True, "-", "estimate gyro bias, initial roll and pitch at rest at start-up (seed 003 §6.7)")
    duration_s: Num = field(0.5, "s", "time at rest averaged by the calibration", gt=0, le=60)


class SensorsConfig(Section):
    encoder: EncoderConfig = EncoderConfig()
    imu: ImuConfig = ImuConfig()
    calibration: CalibrationConfig = CalibrationConfig()


def period_steps(rate_hz: float | None, physics_dt: float, key: str) -> int:
    """Physics steps per sample of a sensor running at ``rate_hz`` (None: every step, 1); ValueError
    naming ``key`` if its period 1/rate_hz is not a whole multiple of ``physics_dt`` [s]."""
    if rate_hz is None:
        return 1
    check_multiple(key, 1.0 / rate_hz, "sim.physics_dt", physics_dt)
    return round(1.0 / (rate_hz * physics_dt))


def check_sensor_rates(sensors: SensorsConfig, physics_dt: float) -> None:
    """For Config's validator: every sensor period is a whole multiple of sim.physics_dt."""
    period_steps(sensors.encoder.rate_hz, physics_dt, "1 / sensors.encoder.rate_hz")
    period_steps(sensors.imu.rate_hz, physics_dt, "1 / sensors.imu.rate_hz")
