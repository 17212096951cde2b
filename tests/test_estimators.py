"""State estimation (issue 4): complementary filter, attitude EKF, leg-kinematics velocity KF.

Closed forms: the complementary filter's tilt error under a gyro bias, the EKF covariance against
scipy's Riccati solution, the sequential KF update against the batch Kalman formulas. Then the
whole estimator on a synthetic trot with known closed-form motion, and offline on a short run of
the simulator (acceptance 6): attitude RMS < 1°, velocity RMS < 0.1 m/s.
"""

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are
from scipy.spatial.transform import Rotation

from legsim.core.config import Config

from legsim.core.config.sim import SimConfig
from legsim.core.config.estimation import (
    AttitudeEkfConfig,
    EstimationConfig,
    check_estimator_rate,
)
from legsim.core.constants import GRAVITY
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.core.measurements import BaseEstimate, SensorReadings
from legsim.core.state import RobotState
from legsim.realism.estimation.attitude import AttitudeEKF, ComplementaryFilter
from legsim.realism.estimation.estimator import StateEstimator, estimate_from_truth
from legsim.realism.estimation.velocity_kf import VelocityKF
from legsim.sim.rig import assemble
from legsim.sim.loop import run
from legsim.task.quadruped.kinematics import leg_fk, leg_jacobian

DT = 0.005  # estimator period [s]
G_W = np.array([0.0, 0.0, -GRAVITY])
GYRO_DENSITY = np.radians(0.01)  # [rad/s/√Hz] (sensors.imu.gyro default)
ACCEL_DENSITY = 1.72e-3  # [m/s²/√Hz] (sensors.imu.accel default)
IMU_RATE_HZ = 1000.0  # the IMU samples at 1 kHz: per-sample σ = density·√rate


def _level_static(filt, gyro_b, accel_b, steps):
    """Run predict + correct with constant readings, no trunk acceleration estimate."""
    no_accel = np.zeros(3)
    for _ in range(steps):
        filt.predict(gyro_b)
        filt.correct(accel_b, no_accel)


@pytest.mark.parametrize("bias", [(0.01, 0.0, 0.0), (0.0, -0.006, 0.0)])
def test_complementary_tilt_error_under_a_gyro_bias_is_bias_times_time_constant(bias):
    """Level trunk at rest, gyro = b, the filter's bias 0: θ̇ = b − θ/τ settles at θ = b·τ; the
    discrete predict-then-correct map θ ← (θ + b dt)(1 − dt/τ) settles at b(τ − dt)."""
    tau, b = 0.5, np.array(bias)
    cf = ComplementaryFilter(tau, reject_m_s2=3.0, dt_s=DT)
    cf.reset(np.zeros(3), 0.0, 0.0)
    _level_static(cf, b, np.array([0.0, 0.0, GRAVITY]), round(20 * tau / DT))
    expected = b[:2] * (tau - DT)
    assert cf.rpy[:2] == pytest.approx(expected, rel=1e-3, abs=1e-9)


def test_complementary_filter_ignores_the_accelerometer_when_the_trunk_accelerates():
    """| |f| − g | = 4 m/s² > 3 m/s²: no correction, the tilt is the bias integral b·t."""
    b = np.array([0.01, 0.0, 0.0])
    cf = ComplementaryFilter(0.5, reject_m_s2=3.0, dt_s=DT)
    cf.reset(np.zeros(3), 0.0, 0.0)
    steps = 200
    _level_static(cf, b, np.array([0.0, 0.0, GRAVITY + 4.0]), steps)
    assert cf.rpy[0] == pytest.approx(b[0] * steps * DT, rel=1e-9)


def test_ekf_covariance_converges_to_the_riccati_solution():
    """Level, at rest, |f| = g: per tilt axis the EKF is the linear filter of x = (δθ, δb),
    F = [[1, −dt], [0, 1]], H = [1, 0], Q = diag(σg² dt, σb² dt), R = σ0². Its a-priori
    covariance X solves the DARE X = F X Fᵀ − F X Hᵀ(H X Hᵀ + R)⁻¹ H X Fᵀ + Q (scipy with
    a = Fᵀ, b = Hᵀ) and the filter's a-posteriori one is X − X Hᵀ(H X Hᵀ + R)⁻¹ H X."""
    sg, sb, s0 = 0.01, 1e-3, 0.05
    ekf = AttitudeEKF(sg, sb, s0, 1.0, 0.02, 0.01, estimate_bias=True, dt_s=DT)
    ekf.reset(np.zeros(3), 0.0, 0.0)
    _level_static(ekf, np.zeros(3), np.array([0.0, 0.0, GRAVITY]), 20000)
    f = np.array([[1.0, -DT], [0.0, 1.0]])
    h = np.array([[1.0, 0.0]])
    x = solve_discrete_are(f.T, h.T, np.diag([sg**2 * DT, sb**2 * DT]), np.array([[s0**2]]))
    posterior = x - x @ h.T @ np.linalg.inv(h @ x @ h.T + s0**2) @ h @ x
    for axis in (0, 1):
        idx = [axis, 3 + axis]
        assert ekf.cov[np.ix_(idx, idx)] == pytest.approx(posterior, rel=1e-6)
    # yaw is unobservable: its variance is the open-loop one, n σg² dt + σ_b0² T² + σb² T³/3 (T = n dt)
    n, horizon = 20000, 20000 * DT
    assert ekf.cov[2, 2] == pytest.approx(n * sg**2 * DT + 0.01**2 * horizon**2 + sb**2 * horizon**3 / 3, rel=0.01)


def test_ekf_learns_the_gyro_bias_that_tilts_the_complementary_filter():
    """Uncalibrated gyro bias 0.3/−0.2 °/s on roll/pitch, noisy IMU at rest, 60 s: the
    complementary filter (τ = 1 s) settles at b(τ − dt); the EKF (bias prior 0.5 °/s, direction
    noise that of the accelerometer at rest, σ_a/g) estimates the bias and its tilt error falls
    below a tenth of that."""
    rng = np.random.default_rng(3)
    b = np.radians([0.3, -0.2, 0.0])
    e = EstimationConfig().ekf
    sigma_a = ACCEL_DENSITY * np.sqrt(IMU_RATE_HZ)
    ekf = AttitudeEKF(e.gyro_noise_density, e.bias_random_walk, sigma_a / GRAVITY, e.adaptive_gain,
                      e.initial_tilt_std_rad, np.radians(0.5), True, DT)
    cf = ComplementaryFilter(1.0, 3.0, DT)
    steps = round(60.0 / DT)
    gyro = b + GYRO_DENSITY * np.sqrt(IMU_RATE_HZ) * rng.standard_normal((steps, 3))
    accel = np.array([0.0, 0.0, GRAVITY]) + sigma_a * rng.standard_normal((steps, 3))
    no_accel, tilt = np.zeros(3), {}
    for filt in (ekf, cf):
        filt.reset(np.zeros(3), 0.0, 0.0)
        history = np.zeros((steps, 2))
        for k in range(steps):
            filt.predict(gyro[k])
            filt.correct(accel[k], no_accel)
            history[k] = filt.rpy[:2]
        tilt[filt] = history[-round(30.0 / DT):].mean(axis=0)  # the last 30 s
    cf_tilt = b[:2] * (1.0 - DT)
    assert tilt[cf] == pytest.approx(cf_tilt, rel=0.05)
    assert np.all(np.abs(tilt[ekf]) < 0.1 * np.abs(cf_tilt))
    assert ekf.gyro_bias_b[:2] == pytest.approx(b[:2], rel=0.05)


def _batch_kf(kf_params, x, cov, rot, angvel_b, accel_b, foot_pos_b, foot_vel_b, stance):
    """The same step written as the textbook KF (numpy, all measurements at once):
    x⁻ = A x + B u, P⁻ = A P Aᵀ + Q, K = P⁻Hᵀ(HP⁻Hᵀ + R)⁻¹, x⁺ = x⁻ + K(y − Hx⁻), P⁺ = (I − KH)P⁻
    (no rolling foot, so stance feet have no input)."""
    dt, var_p, var_v, var_st, var_sw, var_pos, var_pos_sw, var_vel, var_h, use_h, radius, _ = kf_params
    n = 18
    a = np.eye(n)
    a[0:3, 3:6] = dt * np.eye(3)
    u = rot @ accel_b + G_W
    x = a @ x
    x[0:3] += 0.5 * u * dt**2
    x[3:6] += u * dt
    q_diag = np.r_[[var_p] * 3, [var_v] * 3, np.repeat(np.where(stance, var_st, var_sw), 3)]
    cov = a @ cov @ a.T + np.diag(q_diag)
    rows, ys, vars_ = [], [], []
    for i in range(4):
        for k in range(3):
            row = np.zeros(n)
            row[6 + 3 * i + k], row[k] = 1.0, -1.0
            rows.append(row), ys.append((rot @ foot_pos_b[i])[k]), vars_.append(var_pos if stance[i] else var_pos_sw)
        if stance[i]:
            v_meas = -rot @ (foot_vel_b[i] + np.cross(angvel_b, foot_pos_b[i]))
            for k in range(3):
                row = np.zeros(n)
                row[3 + k] = 1.0
                rows.append(row), ys.append(v_meas[k]), vars_.append(var_vel)
            if use_h:
                row = np.zeros(n)
                row[6 + 3 * i + 2] = 1.0
                rows.append(row), ys.append(radius), vars_.append(var_h)
    h, y = np.array(rows), np.array(ys)
    gain = cov @ h.T @ np.linalg.inv(h @ cov @ h.T + np.diag(vars_))
    return x + gain @ (y - h @ x), (np.eye(n) - gain @ h) @ cov


def test_sequential_kf_update_equals_the_batch_kalman_update():
    """Diagonal measurement noise: the 20 scalar updates one after the other give the batch
    Kalman update (to round-off)."""
    rng = np.random.default_rng(7)
    kf = VelocityKF(1e-3, 0.3, 0.01, 2.0, 0.005, 10.0, 0.1, 0.01, 0.02, False, (0.01, 0.05, 0.01), DT)
    quat = Rotation.from_euler("ZYX", [0.3, 0.05, -0.04]).as_quat(scalar_first=True)
    foot_pos_b = np.array([[0.19, 0.13, -0.25], [0.19, -0.13, -0.24], [-0.19, 0.13, -0.26], [-0.19, -0.13, -0.25]])
    kf.reset(quat, foot_pos_b, np.zeros(12))
    stance = np.array([True, False, False, True])
    angvel_b, accel_b = np.array([0.1, -0.2, 0.3]), np.array([0.4, -0.3, 9.9])
    for _ in range(5):  # a populated covariance with correlations
        kf.update(quat, angvel_b, accel_b, foot_pos_b + 0.01 * rng.standard_normal((4, 3)),
                  0.1 * rng.standard_normal((4, 3)), stance, np.zeros(12))
    x0, cov0 = kf.x.copy(), kf.cov.copy()
    foot_vel_b = 0.1 * rng.standard_normal((4, 3))
    kf.update(quat, angvel_b, accel_b, foot_pos_b, foot_vel_b, stance, np.zeros(12))
    rot = Rotation.from_quat(quat, scalar_first=True).as_matrix()
    x_ref, cov_ref = _batch_kf(kf.params, x0, cov0, rot, angvel_b, accel_b, foot_pos_b, foot_vel_b, stance)
    assert kf.x == pytest.approx(x_ref, abs=1e-12)
    assert kf.cov == pytest.approx(cov_ref, abs=1e-12)


# --- the whole estimator on a synthetic trot ---------------------------------------------------

def _rpy_and_rates(t):
    """ZYX angles (3,) [rad] and their rates of the synthetic trunk at t [s]."""
    w1, w2 = 2 * np.pi * 1.3, 2 * np.pi * 0.9
    rpy = np.array([0.05 * np.sin(w1 * t), 0.04 * np.sin(w2 * t + 0.5), 0.3 * t])
    rates = np.array([0.05 * w1 * np.cos(w1 * t), 0.04 * w2 * np.cos(w2 * t + 0.5), 0.3])
    return rpy, rates


def _body_rate(rpy, rates):
    """ω_b of R = Rz(ψ)Ry(θ)Rx(φ): (φ̇ − ψ̇ sθ, θ̇ cφ + ψ̇ cθ sφ, −θ̇ sφ + ψ̇ cθ cφ)."""
    (phi, theta, _), (dphi, dtheta, dpsi) = rpy, rates
    return np.array([
        dphi - dpsi * np.sin(theta),
        dtheta * np.cos(phi) + dpsi * np.cos(theta) * np.sin(phi),
        -dtheta * np.sin(phi) + dpsi * np.cos(theta) * np.cos(phi),
    ])


def _trunk_motion(t):
    """Position (3,) [m] and velocity (3,) [m/s] of the synthetic trunk at t [s]: from rest,
    forward speed 0.4(1 − e^(−t/T)) with T = 0.5 s, plus surge, sway and heave oscillations."""
    w1, w2, w3, ramp = 2 * np.pi * 2.0, 2 * np.pi * 1.5, 2 * np.pi * 2.5, 0.5
    pos = np.array([
        0.4 * (t - ramp * (1 - np.exp(-t / ramp))) + 0.02 * (1 - np.cos(w1 * t)),
        0.03 * (1 - np.cos(w2 * t)),
        0.27 + 0.01 * (1 - np.cos(w3 * t)),
    ])
    vel = np.array([0.4 * (1 - np.exp(-t / ramp)) + 0.02 * w1 * np.sin(w1 * t), 0.03 * w2 * np.sin(w2 * t),
                    0.01 * w3 * np.sin(w3 * t)])
    return pos, vel


def _rotation(t):
    rpy, _ = _rpy_and_rates(t)
    return Rotation.from_euler("ZYX", rpy[::-1]).as_matrix()


NOMINAL_FEET_B = np.array([[0.19, 0.13, -0.27], [0.19, -0.13, -0.27], [-0.19, 0.13, -0.27], [-0.19, -0.13, -0.27]])


def _synthetic_trot(duration_s, rng, gyro_bias):
    """Trot at 2.5 Hz (FL+RR, then FR+RL): a stance foot stays where it touched down (z = 0,
    under its nominal trunk-frame position); leg kinematics with 1 mm and 0.05 m/s of white
    noise; IMU readings integrated over each period (mean rate at the mid-point, mean
    acceleration Δv/dt) with white noise at the 1 kHz IMU's σ (no accelerometer bias: it would
    be a tilt offset of bias/g that no filter can tell from a tilt)."""
    steps = round(duration_s / DT)
    footholds = np.zeros((4, 3))
    out = []
    for k in range(1, steps + 1):
        t = k * DT
        rot = _rotation(t)
        pos, vel = _trunk_motion(t)
        _, vel_before = _trunk_motion(t - DT)
        rpy_mid, rates_mid = _rpy_and_rates(t - DT / 2)
        first_pair = (t * 2.5) % 1.0 < 0.5
        stance = np.array([first_pair, not first_pair, not first_pair, first_pair])
        omega = _body_rate(*_rpy_and_rates(t))
        feet_b, feet_vel_b = NOMINAL_FEET_B.copy(), np.zeros((4, 3))
        for i in range(4):
            if not stance[i]:
                continue
            if k == 1 or not out[-1]["stance"][i]:  # touchdown: the foot lands where it is
                footholds[i] = pos + rot @ NOMINAL_FEET_B[i]
                footholds[i, 2] = 0.0
            feet_b[i] = rot.T @ (footholds[i] - pos)
            feet_vel_b[i] = -np.cross(omega, feet_b[i]) - rot.T @ vel  # world velocity of the foot 0
        accel_w = (vel - vel_before) / DT
        sigma_g, sigma_a = GYRO_DENSITY * np.sqrt(IMU_RATE_HZ), ACCEL_DENSITY * np.sqrt(IMU_RATE_HZ)
        out.append(dict(
            t=t, rot=rot, vel=vel, stance=stance, feet_b=feet_b + 1e-3 * rng.standard_normal((4, 3)),
            feet_vel_b=feet_vel_b + 0.05 * rng.standard_normal((4, 3)),
            gyro=_body_rate(rpy_mid, rates_mid) + gyro_bias + sigma_g * rng.standard_normal(3),
            accel=rot.T @ (accel_w - G_W) + sigma_a * rng.standard_normal(3),
        ))
    return out


def _tilt_error_deg(rot_est, rot_true):
    """Angle between the estimated and the true trunk z axes [deg] (yaw-free)."""
    return np.degrees(np.arccos(np.clip(rot_est[:, 2] @ rot_true[:, 2], -1.0, 1.0)))


def _heading_velocity(rot, vel_w):
    """Velocity in the heading frame Rz(yaw)ᵀ v (what the planner uses; yaw drift cancels)."""
    yaw = np.arctan2(rot[1, 0], rot[0, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * vel_w[0] + s * vel_w[1], -s * vel_w[0] + c * vel_w[1], vel_w[2]])


@pytest.mark.parametrize("kind", ["complementary", "ekf"])
def test_estimator_converges_on_a_synthetic_trot(kind):
    """Rolling, pitching, turning (0.3 rad/s) and bobbing trunk speeding up to 0.4 m/s, gyro
    bias 0.3 °/s calibrated to 0.02 °/s, start 0.3° off in roll and pitch: after 1.5 s the tilt
    error stays under 0.5° and the heading-frame velocity error under 0.05 m/s."""
    rng = np.random.default_rng(11)
    gyro_bias = np.radians([0.3, -0.2, 0.15])
    samples = _synthetic_trot(4.0, rng, gyro_bias)
    # the synthetic trot moves from its first sample: no rest after the reset to warm up in
    est = StateEstimator(EstimationConfig(estimator=kind, compensation_warmup_s=0.0), foot_radius_m=0.0)
    readings = SensorReadings.zeros(12)
    rpy0, _ = _rpy_and_rates(0.0)
    est.reset(gyro_bias + np.radians(0.02), rpy0[0] + np.radians(0.3), rpy0[1] - np.radians(0.3), readings,
              NOMINAL_FEET_B, np.zeros(3))
    tilt, vel_err = [], []
    for s in samples:
        readings.gyro_b[:], readings.accel_b[:] = s["gyro"], s["accel"]
        est.update(readings, s["feet_b"], s["feet_vel_b"], s["stance"])
        if s["t"] > 1.5:
            rot_est = Rotation.from_quat(est.estimate.quat, scalar_first=True).as_matrix()
            tilt.append(_tilt_error_deg(rot_est, s["rot"]))
            vel_err.append(_heading_velocity(rot_est, est.estimate.linvel_w) - _heading_velocity(s["rot"], s["vel"]))
    assert max(tilt) < 0.5
    assert np.max(np.linalg.norm(vel_err, axis=1)) < 0.05


# --- offline on the simulator (acceptance 6) --------------------------------------------------

@pytest.fixture(scope="module")
def trot_run():
    """3 s of the default scenario: recorded truth (200 Hz) and the leg geometry."""
    cfg = Config(sim=SimConfig(duration_s=3.0))
    outcome = run(cfg, np.random.default_rng(0))
    assert outcome.status == "ok"
    return outcome.columns, assemble(cfg).robot.description.legs


def _replay(columns, legs, kind, rng):
    """Feed the estimator SensorReadings made from the recorded truth plus realistic errors:
    gyro bias 0.3/−0.2/0.15 °/s calibrated to 0.02 °/s, accelerometer bias (0.05, −0.03,
    0.08) m/s², white IMU noise of the 1 kHz sensors' σ, roll and pitch calibrated 0.2° off,
    encoder noise 2e-4 rad, joint-rate noise 0.3 rad/s (backward difference at 1 kHz). f is
    Rᵀ(Δv/Δt − g) over each 5 ms row. Returns tilt errors [deg] and heading-frame velocity
    errors (n, 3) [m/s]."""
    n = len(columns["time_s"])
    quat = np.stack([columns[f"base_quat_q{c}"] for c in "wxyz"], axis=1)
    rot = Rotation.from_quat(quat, scalar_first=True).as_matrix()
    vel = np.stack([columns[f"base_vel_w_{a}_mps"] for a in "xyz"], axis=1)
    omega = np.stack([columns[f"base_angvel_b_{a}_radps"] for a in "xyz"], axis=1)
    q = np.stack([columns[f"{j}_q_rad"] for j in JOINT_NAMES], axis=1) + 2e-4 * rng.standard_normal((n, 12))
    qd = np.stack([columns[f"{j}_qd_radps"] for j in JOINT_NAMES], axis=1) + 0.3 * rng.standard_normal((n, 12))
    stance = np.stack([columns[f"{leg}_stance_planned"] for leg in LEGS], axis=1) > 0.5
    accel_w = np.zeros_like(vel)
    accel_w[1:] = np.diff(vel, axis=0) / DT
    gyro_bias, accel_bias = np.radians([0.3, -0.2, 0.15]), np.array([0.05, -0.03, 0.08])
    gyro = omega + gyro_bias + GYRO_DENSITY * np.sqrt(IMU_RATE_HZ) * rng.standard_normal((n, 3))
    accel = (np.einsum("kji,kj->ki", rot, accel_w - G_W) + accel_bias
             + ACCEL_DENSITY * np.sqrt(IMU_RATE_HZ) * rng.standard_normal((n, 3)))

    def feet(k):
        q_legs = q[k].reshape(4, 3)
        pos_b = leg_fk(q_legs, legs) + legs.hip_pos_b
        return pos_b, np.einsum("lij,lj->li", leg_jacobian(q_legs, legs), qd[k].reshape(4, 3))

    # the replay's accelerations are differences of the 200 Hz log (impacts smeared over 5 ms), so
    # the EKF trusts them less than the live 1 kHz IMU (default 0.05 rad, tests/test_realism_scenarios.py)
    cfg = EstimationConfig(estimator=kind, ekf=AttitudeEkfConfig(direction_std_rad=0.2))
    est = StateEstimator(cfg, legs.foot_radius)
    readings = SensorReadings.zeros(12)
    readings.q_rad[:] = q[0]
    est.reset(gyro_bias + np.radians(0.02), columns["base_roll_rad"][0] + np.radians(0.2),
              columns["base_pitch_rad"][0] - np.radians(0.2), readings, feet(0)[0],
              np.array([columns[f"base_pos_w_{a}_m"][0] for a in "xyz"]))
    tilt, vel_err = [], []
    for k in range(1, n):
        readings.gyro_b[:], readings.accel_b[:], readings.q_rad[:] = gyro[k], accel[k], q[k]
        est.update(readings, *feet(k), stance[k])
        rot_est = Rotation.from_quat(est.estimate.quat, scalar_first=True).as_matrix()
        tilt.append(_tilt_error_deg(rot_est, rot[k]))
        vel_err.append(_heading_velocity(rot_est, est.estimate.linvel_w) - _heading_velocity(rot[k], vel[k]))
    return np.array(tilt), np.array(vel_err)


@pytest.mark.parametrize("kind", ["complementary", "ekf"])
def test_estimator_tracks_the_simulated_trot(trot_run, kind):
    """Acceptance 6 offline: 3 s of the default trot (start, 1 s speed ramp, trot at 0.5 m/s):
    tilt RMS < 1°, velocity error RMS (norm) < 0.1 m/s against the simulator's truth."""
    columns, legs = trot_run
    tilt, vel_err = _replay(columns, legs, kind, np.random.default_rng(5))
    assert np.sqrt(np.mean(tilt**2)) < 1.0
    assert np.sqrt(np.mean(np.sum(vel_err**2, axis=1))) < 0.1


def test_estimator_rate_must_be_a_multiple_of_the_control_period():
    check_estimator_rate(EstimationConfig(estimator_dt=0.005), physics_dt=0.001)
    with pytest.raises(ValueError, match="estimation.estimator_dt"):
        check_estimator_rate(EstimationConfig(estimator_dt=0.0025), physics_dt=0.001)


def test_ground_truth_estimate_copies_the_simulator_state():
    state = RobotState.zeros(12, 4, 18)
    state.base_quat[:] = Rotation.from_euler("ZYX", [0.2, 0.1, -0.1]).as_quat(scalar_first=True)
    state.base_rpy[:], state.base_angvel_b[:] = [-0.1, 0.1, 0.2], [0.3, 0.2, 0.1]
    state.base_linvel_w[:], state.base_pos_w[:] = [0.5, 0.0, 0.01], [1.0, 2.0, 0.27]
    out = BaseEstimate.identity()
    estimate_from_truth(state, out)
    for got, want in ((out.quat, state.base_quat), (out.rpy, state.base_rpy), (out.angvel_b, state.base_angvel_b),
                      (out.linvel_w, state.base_linvel_w), (out.pos_w, state.base_pos_w)):
        assert got == pytest.approx(want) and got is not want
