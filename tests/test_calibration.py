"""Start-up calibration (realism/sensors/calibration.py, seed 003 §6.7) against closed forms and scipy.

At rest the gyro mean estimates its bias with standard error σ_g/√n per axis (σ_g = N·√rate);
the accelerometer mean is f = s·Rᵀ(0, 0, g) + b, and for R = Rz(ψ)Ry(θ)Rx(φ)

    Rᵀ(0, 0, 1) = (−sin θ, sin φ cos θ, cos φ cos θ)
    ⇒  φ = atan2(f_y, f_z),   θ = atan2(−f_x, √(f_y² + f_z²))

independent of ψ (yaw is unobservable from gravity).
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from legsim.core.config.sensors import ImuConfig, SensorsConfig
from legsim.core.constants import GRAVITY
from legsim.realism.sensors.calibration import Calibration
from legsim.realism.sensors.imu import SensorSuite

DT = 1e-3  # [s]


def wxyz(rotation: Rotation) -> np.ndarray:
    x, y, z, w = rotation.as_quat()
    return np.array([w, x, y, z])


def calibrate_at_rest(cfg: SensorsConfig, rotation: Rotation, seed: int = 0):
    """Run the suite at rest in attitude ``rotation`` (trunk -> world) until the calibration is done."""
    suite = SensorSuite(cfg, 12, DT, np.random.default_rng(seed))
    cal = Calibration(cfg.calibration.duration_s, cfg.imu.rate_hz or 1.0 / DT)
    quat, k = wxyz(rotation), 0
    while not cal.done:
        r = suite.step(k, np.zeros(12), quat, np.zeros(3), np.zeros(3))
        cal.add(r.gyro_b, r.accel_b)
        k += 1
    return cal.result(), suite


def test_recovers_gyro_bias_and_tilt_at_rest():
    """Default IMU (noise, 120/240 Hz tones, bias random walk, scale factors) with a known bias
    (0.3, −0.2, 0.15) °/s, no mounting error and no accelerometer bias, trunk at roll 5°, pitch
    −3°, yaw 40° for 0.5 s (n = 500): the bias within 4·σ_g/√n = 4·(1.745e-4·√1000)/√500 =
    9.9e-4 rad/s per axis, roll and pitch within 0.1°, |g| = 1.005·9.81 within 4·σ_a/√n."""
    imu = ImuConfig(misalignment_rpy_rad=(0.0, 0.0, 0.0), accel={"bias_m_s2": (0.0, 0.0, 0.0)})
    cfg = SensorsConfig(imu=imu)
    roll, pitch = math.radians(5.0), math.radians(-3.0)
    result, suite = calibrate_at_rest(cfg, Rotation.from_euler("ZYX", [math.radians(40.0), pitch, roll]))
    n = result.n_samples
    assert n == 500
    sigma_g = imu.gyro.noise_density * math.sqrt(imu.rate_hz or 1.0 / DT)
    np.testing.assert_allclose(result.gyro_bias_b, imu.gyro.initial_bias_rad_s, rtol=0, atol=4 * sigma_g / math.sqrt(n))
    assert abs(math.degrees(result.roll_rad - roll)) < 0.1
    assert abs(math.degrees(result.pitch_rad - pitch)) < 0.1
    sigma_a = imu.accel.noise_density * math.sqrt(imu.rate_hz or 1.0 / DT)
    assert result.gravity_m_s2 == pytest.approx(1.005 * GRAVITY, abs=4 * sigma_a / math.sqrt(n))


def test_yaw_does_not_change_the_calibration():
    """Same seed, same roll and pitch, yaw 0° and 70°: the accelerometer sees the same gravity
    vector, so the results agree to rounding."""
    cfg = SensorsConfig()
    a, _ = calibrate_at_rest(cfg, Rotation.from_euler("ZYX", [0.0, 0.1, -0.2]))
    b, _ = calibrate_at_rest(cfg, Rotation.from_euler("ZYX", [math.radians(70.0), 0.1, -0.2]))
    np.testing.assert_allclose([a.roll_rad, a.pitch_rad, a.gravity_m_s2], [b.roll_rad, b.pitch_rad, b.gravity_m_s2],
                               atol=1e-12)
    np.testing.assert_allclose(a.gyro_bias_b, b.gyro_bias_b, atol=1e-15)


def test_mounting_error_and_accelerometer_bias_tilt_the_estimate():
    """Level trunk. A 0.5° roll mounting error (seed 003 §6.7) is read as roll 0.5°; an
    accelerometer bias b_x = 0.05 m/s² as pitch atan2(−b_x, 1.005·g) = −0.29°; both within 0.02°
    (noise: σ_a/(g√n) ≈ 0.0006°)."""
    level = Rotation.identity()
    mounted, _ = calibrate_at_rest(SensorsConfig(imu=ImuConfig(accel={"bias_m_s2": (0.0, 0.0, 0.0)})), level)
    assert math.degrees(mounted.roll_rad) == pytest.approx(0.5, abs=0.02)
    assert math.degrees(mounted.pitch_rad) == pytest.approx(0.0, abs=0.02)
    biased_imu = ImuConfig(misalignment_rpy_rad=(0.0, 0.0, 0.0), accel={"bias_m_s2": (0.05, 0.0, 0.0)})
    biased, _ = calibrate_at_rest(SensorsConfig(imu=biased_imu), level)
    assert math.degrees(biased.pitch_rad) == pytest.approx(math.degrees(math.atan2(-0.05, 1.005 * GRAVITY)), abs=0.02)
    assert math.degrees(biased.roll_rad) == pytest.approx(0.0, abs=0.02)


@pytest.mark.parametrize("seed", range(5))
def test_roll_pitch_formula_matches_scipy_euler_angles(seed):
    """Noise-free specific force f = Rᵀ(0, 0, g) of a random attitude (|pitch| < 90°): roll and
    pitch equal scipy's intrinsic ZYX angles, |f| = g."""
    rotation = Rotation.random(random_state=seed)
    yaw, pitch, roll = rotation.as_euler("ZYX")
    cal = Calibration(0.001, 1000.0)
    cal.add(np.zeros(3), rotation.as_matrix().T @ np.array([0.0, 0.0, GRAVITY]))
    result = cal.result()
    assert (result.roll_rad, result.pitch_rad) == pytest.approx((roll, pitch), abs=1e-12)
    assert result.gravity_m_s2 == pytest.approx(GRAVITY, rel=1e-14)


def test_sample_count_and_averaging():
    """0.5 s at 1 kHz = 500 samples: add() says done at the 500th and ignores later samples;
    the bias is the mean; no result before the first sample."""
    cal = Calibration(0.5, 1000.0)
    with pytest.raises(RuntimeError):
        cal.result()
    up = np.array([0.0, 0.0, GRAVITY])
    flags = [cal.add(np.array([i, -2.0 * i, 1.0]), up) for i in range(500)]
    assert flags[-1] and not any(flags[:-1])
    cal.add(np.full(3, 1e6), up)
    result = cal.result()
    assert result.n_samples == 500
    np.testing.assert_allclose(result.gyro_bias_b, [249.5, -499.0, 1.0], rtol=1e-14)
