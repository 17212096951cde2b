"""Sensor models (realism/sensors/encoders.py, realism/sensors/imu.py) against closed forms and scipy.

Encoders: q_meas = LSB·round((q + σn)/LSB), LSB = 2π/2^bits. For angles spread over many LSB the
quantisation error e = q_meas − q is uniform on [−LSB/2, LSB/2]: mean 0, variance LSB²/12; with
noise it adds independently: variance LSB²/12 + σ².
Gyro: y = sat(s ⊙ Mᵀω + b + σn + Σ A sin 2πft), b += K√T n' per sample, σ = N·√(1/T).
Overlapping Allan variance of samples y_k at τ0 = T, with θ_k = τ0·Σ_{i<k} y_i and τ = mτ0:

    σ²(τ) = 1 / (2τ²(L − 2m)) · Σ_k (θ_{k+2m} − 2θ_{k+m} + θ_k)²      (L + 1 values of θ)

white rate noise of density N gives σ(τ) = N/√τ (slope −1/2), a rate random walk K gives
σ(τ) = K√(τ/3) (slope +1/2) (IEEE Std 952, Annex C). The two-sided PSD of white noise of
per-sample variance σ² at rate fs is σ²/fs = N².
Accelerometer: f = sat(s ⊙ MᵀRᵀ(a_w − g_w) + b + σn), g_w = (0, 0, −9.81) m/s², a_w the truth
velocity differenced over the IMU period.
"""

import math

import numpy as np
import pytest
from scipy import signal, stats

from legsim.control.filters import notch
from legsim.core.config.sensors import (
    EncoderConfig,
    ImuConfig,
    SensorsConfig,
    check_sensor_rates,
)
from legsim.core.constants import GRAVITY
from legsim.core.rotations import quat_from_axis_angle
from legsim.realism.sensors.encoders import Encoders, lsb_rad
from legsim.realism.sensors.imu import Imu, SensorSuite, mounting_matrix
from legsim.realism.sensors.noise import NormalBlock

DT = 1e-3  # [s] physics step
LEVEL = np.array([1.0, 0.0, 0.0, 0.0])  # identity quaternion (w, x, y, z)
ZERO3 = np.zeros(3)
# a gyro and an accelerometer with no error at all, to switch single errors on in a test
NO_GYRO_ERRORS = dict(noise_density=0.0, rate_random_walk=0.0, initial_bias_rad_s=(0.0, 0.0, 0.0), scale_factor=1.0,
                      range_rad_s=1e9, interference_hz=(), interference_amplitude_rad_s=())
NO_ACCEL_ERRORS = dict(noise_density=0.0, bias_m_s2=(0.0, 0.0, 0.0), scale_factor=1.0, range_m_s2=1e9)


def imu_config(gyro=None, accel=None, **imu) -> ImuConfig:
    """An IMU with no errors except those given (gyro/accel: GyroConfig/AccelConfig fields)."""
    return ImuConfig.model_validate({"misalignment_rpy_rad": (0.0, 0.0, 0.0), **imu,
                                     "gyro": {**NO_GYRO_ERRORS, **(gyro or {})},
                                     "accel": {**NO_ACCEL_ERRORS, **(accel or {})}})


def record(imu: Imu, n: int, quat=LEVEL, angvel_b=ZERO3, linvel_w=ZERO3) -> tuple[np.ndarray, np.ndarray]:
    """n IMU samples at constant truth -> gyro (n, 3) [rad/s], accel (n, 3) [m/s²]."""
    gyro, accel = np.empty((n, 3)), np.empty((n, 3))
    every = imu.period_steps
    for i in range(n):
        imu.step(i * every, quat, angvel_b, linvel_w)
        gyro[i], accel[i] = imu.gyro_b, imu.accel_b
    return gyro, accel


def allan_variance(y: np.ndarray, fs: float, ms: np.ndarray) -> np.ndarray:
    """Overlapping Allan variance of y (L, c) sampled at fs [Hz] at τ = ms/fs -> (len(ms), c)."""
    theta = np.vstack([np.zeros((1, y.shape[1])), np.cumsum(y, axis=0) / fs])
    out = []
    for m in ms:
        d = theta[2 * m:] - 2 * theta[m:-m] + theta[:-2 * m]
        out.append(np.mean(d**2, axis=0) / (2 * (m / fs) ** 2))
    return np.array(out)


def log_slope(tau: np.ndarray, adev: np.ndarray) -> float:
    """Least-squares slope of log σ against log τ."""
    return float(np.polyfit(np.log(tau), np.log(adev), 1)[0])


def tone_amplitude(y: np.ndarray, t: np.ndarray, freq_hz: float) -> float:
    """Least-squares amplitude of the freq_hz sinusoid in y(t) (with a constant)."""
    cols = np.column_stack([np.ones_like(t), np.sin(2 * np.pi * freq_hz * t), np.cos(2 * np.pi * freq_hz * t)])
    coef, *_ = np.linalg.lstsq(cols, y, rcond=None)
    return float(math.hypot(coef[1], coef[2]))


# -- block-drawn noise -------------------------------------------------------------------------
def test_normal_block_hands_out_the_generators_stream_row_by_row_across_refills():
    """Blocks of 4 rows, read 10 rows: the same numbers as one draw of (10, 3) from the same seed
    (nothing reused or skipped at a refill, deterministic)."""
    block = NormalBlock(np.random.default_rng(9), 3, rows=4)
    rows = []
    for _ in range(10):
        rows.append(block.values[block.next_row()].copy())
    expected = np.random.default_rng(9).standard_normal((12, 3))[:10]
    np.testing.assert_array_equal(np.array(rows), expected)


# -- encoders ----------------------------------------------------------------------------------
def encoder_errors(cfg: EncoderConfig, n_steps: int, seed=0) -> np.ndarray:
    """Errors q_meas − q (n_steps·12,) for angles drawn uniformly in [−π, π]."""
    enc = Encoders(cfg, 12, DT, np.random.default_rng(seed))
    q = np.random.default_rng(seed + 100).uniform(-np.pi, np.pi, (n_steps, 12))
    err = np.empty_like(q)
    for k in range(n_steps):
        enc.step(k, q[k])
        err[k] = enc.q_rad - q[k]
    return err.ravel()


def test_lsb_of_14_bit_encoder():
    """14 bit per turn (seed 000 §5.5): 2π/16384 = 3.835e-4 rad = 0.02197°."""
    assert lsb_rad(14) == pytest.approx(2 * np.pi / 16384, rel=1e-15)
    assert math.degrees(lsb_rad(14)) == pytest.approx(0.021973, abs=1e-6)


def test_encoder_quantisation_error_is_uniform_within_half_an_lsb():
    """Noise off: |e| ≤ LSB/2, readings are whole multiples of the LSB, mean 0 (within 5 standard
    errors LSB/√(12 n)), variance LSB²/12 within 5 %, and a KS test against U(−LSB/2, LSB/2)
    does not reject (p > 0.01)."""
    cfg = EncoderConfig(noise_std_rad=0.0)
    lsb = lsb_rad(cfg.resolution_bits)
    err = encoder_errors(cfg, 20000)
    assert np.abs(err).max() <= lsb / 2 * (1 + 1e-9)
    assert abs(err.mean()) < 5 * lsb / math.sqrt(12 * err.size)
    assert err.var() == pytest.approx(lsb**2 / 12, rel=0.05)
    assert stats.kstest(err, stats.uniform(loc=-lsb / 2, scale=lsb).cdf).pvalue > 0.01
    enc = Encoders(cfg, 3, DT, np.random.default_rng(0))
    enc.step(0, np.array([0.1, -1.0, 2.5]))
    steps = enc.q_rad / lsb
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)


def test_encoder_noise_adds_its_variance_to_the_quantisation_error():
    """Default noise σ = 0.01° (seed 003 §6.1): Var(e) = LSB²/12 + σ² within 5 %, mean 0."""
    cfg = EncoderConfig()
    lsb, sigma = lsb_rad(cfg.resolution_bits), cfg.noise_std_rad
    err = encoder_errors(cfg, 20000)
    expected = lsb**2 / 12 + sigma**2
    assert err.var() == pytest.approx(expected, rel=0.05)
    assert abs(err.mean()) < 5 * math.sqrt(expected / err.size)


def test_encoder_samples_at_its_rate_and_holds():
    """250 Hz at a 1 ms physics step: a new reading every 4th step (time_s = that step's time),
    held in between while the true angle keeps moving (q = 0.01·k rad)."""
    enc = Encoders(EncoderConfig(rate_hz=250.0, noise_std_rad=0.0), 2, DT, np.random.default_rng(0))
    lsb = enc.lsb_rad
    for k in range(12):
        q = np.full(2, 0.01 * k)
        assert enc.step(k, q) == (k % 4 == 0)
        sampled_k = k - k % 4
        np.testing.assert_allclose(enc.q_rad, lsb * np.round(0.01 * sampled_k / lsb), atol=1e-15)
        assert enc.time_s == pytest.approx(sampled_k * DT)


def test_sensor_rates_must_divide_into_physics_steps():
    """A period of 1/300 s is not a whole number of 1 ms steps: a clear error naming the key,
    from the models and from check_sensor_rates (for Config's validator); 250 Hz is 4 steps."""
    with pytest.raises(ValueError, match="sensors.encoder.rate_hz"):
        Encoders(EncoderConfig(rate_hz=300.0), 12, DT, np.random.default_rng(0))
    with pytest.raises(ValueError, match="sensors.imu.rate_hz"):
        check_sensor_rates(SensorsConfig(imu=ImuConfig(rate_hz=300.0)), DT)
    check_sensor_rates(SensorsConfig(encoder=EncoderConfig(rate_hz=250.0), imu=ImuConfig(rate_hz=250.0)), DT)
    assert Imu(ImuConfig(rate_hz=250.0), DT, np.random.default_rng(0)).period_steps == 4


def test_disabled_encoders_read_the_truth_every_step():
    enc = Encoders(EncoderConfig(enabled=False, rate_hz=250.0), 3, DT, np.random.default_rng(0))
    for k in range(5):
        q = np.array([0.123456789, -1.0, 2.0]) * (k + 1)
        assert enc.step(k, q)
        np.testing.assert_array_equal(enc.q_rad, q)


# -- gyro noise: Allan deviation and PSD --------------------------------------------------------
def test_gyro_allan_deviation_shows_white_noise_and_rate_random_walk():
    """10⁶ samples at 1 kHz (1000 s), zero true rate, N = 0.01 °/s/√Hz, K = 1e-3 rad/s/√s (large,
    so that the crossover τ = √3·N/K = 0.3 s lies inside the record); Allan variance averaged over
    the three axes. Short τ (1–20 ms): slope −1/2 ± 0.05 and σ = N/√τ within 10 %. Long τ
    (3–30 s, ≥ 33 clusters): slope +1/2 ± 0.15 and σ = K√(τ/3) within 20 % (over 20 seeds of
    this record length the estimate at 30 s scattered by −12/+7 %)."""
    n_density, k_rrw, fs = math.radians(0.01), 1e-3, 1000.0
    imu = Imu(imu_config(gyro=dict(noise_density=n_density, rate_random_walk=k_rrw)), DT, np.random.default_rng(7))
    gyro, _ = record(imu, 1_000_000)
    short_m, long_m = np.array([1, 2, 5, 10, 20]), np.array([3000, 5000, 10000, 20000, 30000])
    short_tau, long_tau = short_m / fs, long_m / fs
    short_adev = np.sqrt(allan_variance(gyro, fs, short_m).mean(axis=1))
    long_adev = np.sqrt(allan_variance(gyro, fs, long_m).mean(axis=1))
    assert log_slope(short_tau, short_adev) == pytest.approx(-0.5, abs=0.05)
    np.testing.assert_allclose(short_adev, n_density / np.sqrt(short_tau), rtol=0.10)
    assert log_slope(long_tau, long_adev) == pytest.approx(0.5, abs=0.15)
    np.testing.assert_allclose(long_adev, k_rrw * np.sqrt(long_tau / 3), rtol=0.20)


def test_gyro_bias_walks_with_steps_of_k_root_t():
    """White noise off, zero rate, K = 1e-3 rad/s/√s at 500 Hz: each reading is the true bias
    held before the sample (the first one the initial bias), and the increments between samples
    have mean 0 and standard deviation K·√T = 1e-3·√0.002 = 4.47e-5 rad/s (within 3 %, 20 000
    increments per axis)."""
    k_rrw, period_s = 1e-3, 0.002
    imu = Imu(imu_config(gyro=dict(rate_random_walk=k_rrw, initial_bias_rad_s=(0.01, 0.0, -0.01)), rate_hz=500.0),
              DT, np.random.default_rng(4))
    bias_before = imu.gyro_bias_b.copy()
    np.testing.assert_array_equal(bias_before, [0.01, 0.0, -0.01])
    imu.step(0, LEVEL, ZERO3, ZERO3)
    np.testing.assert_array_equal(imu.gyro_b, bias_before)
    gyro, _ = record(imu, 20001)
    steps = np.diff(gyro, axis=0)
    np.testing.assert_allclose(steps.std(axis=0), k_rrw * math.sqrt(period_s), rtol=0.03)
    assert np.all(np.abs(steps.mean(axis=0)) < 4 * k_rrw * math.sqrt(period_s) / math.sqrt(len(steps)))


@pytest.mark.parametrize("rate_hz", [1000.0, 500.0])
def test_white_noise_densities_from_the_psd(rate_hz):
    """Two-sided Welch PSD of 2^16 samples (no random walk, no tones) equals N² per axis: its
    mean over the band above 5 Hz within 10 % of N² for the gyro (N = 3e-4 rad/s/√Hz) and the
    accelerometer (1.72e-3 m/s²/√Hz); also at 500 Hz, where σ = N·√500 per sample."""
    gyro_n, accel_n = 3e-4, 1.72e-3
    cfg = imu_config(gyro=dict(noise_density=gyro_n), accel=dict(noise_density=accel_n), rate_hz=rate_hz)
    imu = Imu(cfg, DT, np.random.default_rng(3))
    gyro, accel = record(imu, 2**16)
    for y, density in ((gyro, gyro_n), (accel - accel.mean(axis=0), accel_n)):
        f, psd = signal.welch(y, fs=rate_hz, nperseg=1024, axis=0, return_onesided=False)
        band = np.abs(f) > 5.0
        np.testing.assert_allclose(psd[band].mean(axis=0), density**2, rtol=0.10)


# -- closed-form errors ------------------------------------------------------------------------
def test_gyro_scale_factor_bias_and_saturation():
    """Per-axis scale (1.01, 0.99, 1.02) and bias: y = s⊙ω + b exactly; rates beyond ±200 °/s
    clip at ±3.4907 rad/s."""
    scale, bias = (1.01, 0.99, 1.02), (0.01, -0.02, 0.03)
    imu = Imu(imu_config(gyro=dict(scale_factor=scale, initial_bias_rad_s=bias, range_rad_s=math.radians(200))),
              DT, np.random.default_rng(0))
    omega = np.array([0.5, -0.2, 1.0])
    imu.step(0, LEVEL, omega, ZERO3)
    np.testing.assert_allclose(imu.gyro_b, np.array(scale) * omega + bias, rtol=0, atol=1e-15)
    imu.step(1, LEVEL, np.array([5.0, -5.0, 1.0]), ZERO3)
    np.testing.assert_allclose(imu.gyro_b, [math.radians(200), -math.radians(200), 1.02 + 0.03], atol=1e-15)


def test_misalignment_rotates_gyro_and_accelerometer():
    """A constant 1 rad/s about trunk z with the IMU rolled 3° about x reads (0, sin 3°, cos 3°);
    the level trunk at rest reads f = Mᵀ(0, 0, g) = (0, g sin 3°, g cos 3°). Yawed 10°: 1 rad/s
    about trunk x reads (cos 10°, −sin 10°, 0) and the accelerometer (0, 0, g)."""
    a = math.radians(3.0)
    imu = Imu(imu_config(misalignment_rpy_rad=(a, 0.0, 0.0)), DT, np.random.default_rng(0))
    imu.step(0, LEVEL, np.array([0.0, 0.0, 1.0]), ZERO3)
    np.testing.assert_allclose(imu.gyro_b, [0.0, math.sin(a), math.cos(a)], atol=1e-15)
    np.testing.assert_allclose(imu.accel_b, GRAVITY * np.array([0.0, math.sin(a), math.cos(a)]), atol=1e-14)
    b = math.radians(10.0)
    imu = Imu(imu_config(misalignment_rpy_rad=(0.0, 0.0, b)), DT, np.random.default_rng(0))
    imu.step(0, LEVEL, np.array([1.0, 0.0, 0.0]), ZERO3)
    np.testing.assert_allclose(imu.gyro_b, [math.cos(b), -math.sin(b), 0.0], atol=1e-15)
    np.testing.assert_allclose(imu.accel_b, [0.0, 0.0, GRAVITY], atol=1e-14)


def test_mounting_matrix_is_zyx():
    """M = Rz(ψ)Ry(θ)Rx(φ) against scipy's intrinsic 'ZYX' Euler angles (ψ, θ, φ)."""
    from scipy.spatial.transform import Rotation

    rpy = (0.3, -0.2, 1.1)
    expected = Rotation.from_euler("ZYX", rpy[::-1]).as_matrix()
    np.testing.assert_allclose(mounting_matrix(rpy), expected, atol=1e-15)


def test_specific_force_from_differenced_velocity_in_a_rotated_trunk():
    """Trunk yawed 90° accelerating at a_w = (2, 0, 0) m/s² (v_w = a_w·t): f = Rᵀ(a_w − g_w) =
    Rz(90°)ᵀ(2, 0, 9.81) = (0, −2, 9.81); then with scale 1.005 and bias b: 1.005·f + b."""
    quat = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), math.pi / 2)
    accel_w, expected = np.array([2.0, 0.0, 0.0]), np.array([0.0, -2.0, GRAVITY])
    for accel_cfg, scale, bias in (({}, 1.0, ZERO3), (dict(scale_factor=1.005, bias_m_s2=(0.1, 0.2, 0.3)), 1.005,
                                                      np.array([0.1, 0.2, 0.3]))):
        imu = Imu(imu_config(accel=accel_cfg), DT, np.random.default_rng(0))
        for k in range(3):
            imu.step(k, quat, ZERO3, accel_w * k * DT)
        np.testing.assert_allclose(imu.accel_b, scale * expected + bias, atol=1e-9)


def test_accelerometer_differences_over_the_imu_period_and_saturates():
    """At 250 Hz (4 physics steps) a velocity jump of 0.2 m/s along z between two samples reads
    as the mean acceleration 0.2 / 0.004 = 50 m/s² over that period: f_z = 50 + 9.81; the first
    sample assumes rest (f_z = g). A jump of 1 m/s (250 m/s² + g) clips at 16 g = 156.9 m/s²."""
    imu = Imu(imu_config(rate_hz=250.0, accel=dict(range_m_s2=16 * 9.80665)), DT, np.random.default_rng(0))
    v = np.array([0.0, 0.0, 0.3])
    imu.step(0, LEVEL, ZERO3, v)
    assert imu.accel_b[2] == pytest.approx(GRAVITY, abs=1e-12)
    imu.step(2, LEVEL, ZERO3, v + [0.0, 0.0, 0.1])  # not a sample step: ignored
    imu.step(4, LEVEL, ZERO3, v + [0.0, 0.0, 0.2])
    np.testing.assert_allclose(imu.accel_b, [0.0, 0.0, 50.0 + GRAVITY], atol=1e-9)
    imu.step(8, LEVEL, ZERO3, v + [0.0, 0.0, 1.2])
    assert imu.accel_b[2] == pytest.approx(16 * 9.80665, abs=1e-12)


def test_disabled_imu_reads_the_truth_in_the_trunk_frame_every_step():
    """imu.enabled = false (default errors and misalignment otherwise): gyro = ω_b exactly, the
    accelerometer Rᵀ(a − g) from one-step differencing, at every physics step."""
    cfg = ImuConfig(enabled=False, rate_hz=250.0)
    imu = Imu(cfg, DT, np.random.default_rng(0))
    quat = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), math.pi / 2)  # rolled 90° about x: world up = trunk +y
    omega = np.array([0.1, -0.2, 0.3])
    for k in range(3):
        assert imu.step(k, quat, omega, np.array([0.0, 0.0, 0.5 * k * DT]))  # a_w = (0, 0, 0.5)
        np.testing.assert_array_equal(imu.gyro_b, omega)
    np.testing.assert_allclose(imu.accel_b, [0.0, 0.5 + GRAVITY, 0.0], atol=1e-9)


# -- interference ------------------------------------------------------------------------------
def test_mains_interference_is_in_the_psd_and_removed_by_notches():
    """Tones 120 Hz (0.02 rad/s) and 240 Hz (0.01 rad/s) on top of the default white noise: the
    fitted amplitudes match (within 5 %), the one-sided PSD at each tone stands > 100× above the
    median noise floor, and two notches (control.filters.notch, Q = 30) cut each tone below 3 %
    of its amplitude (fit after a 0.5 s transient) while the floor elsewhere stays within 10 %."""
    tones_hz, amps = (120.0, 240.0), (0.02, 0.01)
    cfg = imu_config(gyro=dict(noise_density=math.radians(0.01), interference_hz=tones_hz,
                               interference_amplitude_rad_s=amps))
    gyro, _ = record(Imu(cfg, DT, np.random.default_rng(5)), 8192)
    t = np.arange(len(gyro)) * DT
    filters = [notch(f, 30.0, DT, 3) for f in tones_hz]
    filtered = np.empty_like(gyro)
    for i, row in enumerate(gyro):
        x = row
        for filt in filters:
            x = filt.step(x)
        filtered[i] = x
    f, psd = signal.welch(gyro[:, 0], fs=1000.0, nperseg=1024)
    _, psd_filtered = signal.welch(filtered[500:, 0], fs=1000.0, nperseg=1024)
    floor = np.median(psd)
    away = (np.abs(f - 120) > 20) & (np.abs(f - 240) > 20)
    assert np.median(psd_filtered[away]) == pytest.approx(np.median(psd[away]), rel=0.10)
    for tone_hz, amp in zip(tones_hz, amps):
        assert psd[np.argmin(np.abs(f - tone_hz))] > 100 * floor
        for axis in range(3):
            assert tone_amplitude(gyro[:, axis], t, tone_hz) == pytest.approx(amp, rel=0.05)
            assert tone_amplitude(filtered[500:, axis], t[500:], tone_hz) < 0.03 * amp


# -- the suite ---------------------------------------------------------------------------------
def run_suite(cfg: SensorsConfig, seed: int, n: int = 50) -> np.ndarray:
    """n steps of a moving truth -> (n, 12 + 3 + 3) readings."""
    suite = SensorSuite(cfg, 12, DT, np.random.default_rng(seed))
    out = np.empty((n, 18))
    for k in range(n):
        r = suite.step(k, np.full(12, 0.01 * k), LEVEL, np.array([0.0, 0.0, 0.1]), np.array([0.001 * k, 0, 0]))
        out[k] = np.concatenate([r.q_rad, r.gyro_b, r.accel_b])
    return out


def test_suite_is_deterministic_and_its_sensors_draw_independent_streams():
    """Same seed: identical readings bit for bit; another seed: different. Switching the
    encoders off leaves the IMU's numbers unchanged (each sensor has its own child stream)."""
    cfg = SensorsConfig()
    a, b, c = run_suite(cfg, 1), run_suite(cfg, 1), run_suite(cfg, 2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[:, 12:], c[:, 12:]) and not np.array_equal(a[:, :12], c[:, :12])
    no_encoders = run_suite(SensorsConfig(encoder=EncoderConfig(enabled=False)), 1)
    np.testing.assert_array_equal(no_encoders[:, 12:], a[:, 12:])
    np.testing.assert_array_equal(no_encoders[:, :12], np.full((12, 50), 0.01 * np.arange(50)).T)


def test_suite_fills_one_readings_object_with_the_latest_sample_time():
    """Encoders at 500 Hz, IMU at 250 Hz: time_s is the latest sample of either; the readings'
    arrays are the sensors' buffers (no copies)."""
    cfg = SensorsConfig(encoder=EncoderConfig(rate_hz=500.0), imu=ImuConfig(rate_hz=250.0))
    suite = SensorSuite(cfg, 12, DT, np.random.default_rng(0))
    times = [suite.step(k, np.zeros(12), LEVEL, ZERO3, ZERO3).time_s for k in range(9)]
    np.testing.assert_allclose(times, np.array([0, 0, 2, 2, 4, 4, 6, 6, 8]) * DT)
    assert suite.readings.q_rad is suite.encoders.q_rad and suite.readings.gyro_b is suite.imu.gyro_b
    assert suite.imu.time_s == pytest.approx(8 * DT) and suite.encoders.time_s == pytest.approx(8 * DT)
