"""Scenario tests of the realism layer (issue 4, acceptance 6, 8, 9): what a user checks after a
run with realistic sensing, buses and faults."""

import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.sim.loop import run

PUSH_SURVIVED_N, PUSH_FELL_N = 100.0, 150.0  # lateral pushes of 0.1 s at t = 3 s (docs/realism.md: threshold)


def simulate(scenario: str, *sets: str, duration_s: float | None = None):
    _, cfg = load_config(scenario, list(sets), None, duration_s)
    return run(cfg, np.random.default_rng(cfg.sim.seed))


@pytest.fixture(scope="module")
def default_trot():
    return simulate("default")


def test_ekf_tracks_attitude_and_velocity_on_the_default_trot(default_trot):
    """Acceptance 6: with the default realistic sensors (14-bit encoders, a BMI088-class IMU with
    bias, noise and a 0.5° mounting error) and buses, after the 0.5 s calibration the EKF's roll
    and pitch error RMS is < 1° and its velocity error RMS < 0.1 m/s against the simulator's truth,
    and the robot — planning and controlling on that estimate — trots the whole 10 s. Velocity is
    compared in the heading frame (the estimate's world frame turns with its own yaw)."""
    c, s = default_trot.columns, default_trot.summary
    assert default_trot.status == "ok" and s["estimator"] == "ekf" and s["distance_m"] > 4.0
    after = c["time_s"] > 1.0
    attitude_err = np.rad2deg(np.stack([c["est_base_roll_rad"] - c["base_roll_rad"],
                                        c["est_base_pitch_rad"] - c["base_pitch_rad"]]))[:, after]
    attitude_rms = np.sqrt(np.mean(attitude_err**2, axis=1))
    print("attitude error RMS roll, pitch [deg]", attitude_rms)
    assert np.all(attitude_rms < 1.0)
    yaw_true, yaw_est = c["base_yaw_rad"][after], c["est_base_yaw_rad"][after]
    v_true = _heading(c["base_vel_w_x_mps"][after], c["base_vel_w_y_mps"][after], yaw_true)
    v_est = _heading(c["est_base_vel_w_x_mps"][after], c["est_base_vel_w_y_mps"][after], yaw_est)
    velocity_rms = float(np.sqrt(np.mean(np.sum((v_est - v_true) ** 2, axis=0))))
    print("heading-frame velocity error RMS [m/s]", velocity_rms)
    assert velocity_rms < 0.1


def _heading(vx, vy, yaw):
    """World-frame planar velocity rotated into the heading frame: Rz(yaw)ᵀ v, (2, n)."""
    return np.stack([np.cos(yaw) * vx + np.sin(yaw) * vy, -np.sin(yaw) * vx + np.cos(yaw) * vy])


def test_the_ideal_scenario_switches_every_model_off():
    """`ideal`: perfect sensors every step, no buses, ground truth: the encoder angles the robot
    side records equal the true angles and the commands reach the motors in the same step."""
    outcome = simulate("ideal", duration_s=1.0)
    c = outcome.columns
    assert outcome.status == "ok" and outcome.summary["estimator"] == "ground_truth"
    np.testing.assert_array_equal(c["FL_knee_q_meas_rad"], c["FL_knee_q_rad"])
    np.testing.assert_array_equal(c["FL_knee_tau_motor_cmd_Nm"], c["FL_knee_tau_cmd_Nm"])


def test_rl_leg_failure_while_standing_lies_down_in_a_controlled_way():
    """Acceptance 8: standing (gait `stand`), the RL drivers fail at 2 s (zero torque). Three legs
    could hold the trunk only with its centre of mass moved inside their support triangle, which
    this planner does not do, so the robot lies down instead (what a real robot's protective stop
    does): the trunk ends level within 10° at the lie-down height, 0.15 m, without a fall or a
    safety stop, and the events say so."""
    outcome = simulate("default", 'gait.kind="stand"', 'faults=[{at_s=2.0, kind="leg_failure", leg="RL"}]',
                       duration_s=7.0)
    s, c = outcome.summary, outcome.columns
    assert outcome.status == "ok" and s["safety_events"] == []
    last = c["time_s"] > 6.5
    assert abs(np.rad2deg(c["base_roll_rad"][last]).mean()) < 10 and abs(np.rad2deg(c["base_pitch_rad"][last]).mean()) < 10
    assert c["base_height_m"][last].mean() == pytest.approx(0.15, abs=0.02)
    assert [e["event"] for e in s["events"]] == ["lying down to 0.15 m", "leg_failure starts"]
    assert s["faults"][0]["recovered"] is True
    assert np.abs(c["RL_knee_tau_Nm"][c["time_s"] > 2.01]).max() < 1e-3  # the failed motor: no torque


def test_default_trot_survives_ten_percent_can_loss():
    """Acceptance 8: from 2 s on, 10 % of the joint-state and command messages are lost (held
    last values): the default trot does not fall; the buses counted the losses."""
    outcome = simulate("default", 'faults=[{at_s=2.0, kind="can_loss", value=0.1}]')
    s = outcome.summary
    assert outcome.status == "ok" and s["faults"][0]["recovered"] is True
    command = s["bus_messages"]["buses.command"]
    lost_share = command["lost"] / command["sent"]
    assert 0.06 < lost_share < 0.1  # 10 % of the 8 s after the fault, of 10 s of messages


@pytest.mark.parametrize("force_N, survives", [(PUSH_SURVIVED_N, True), (PUSH_FELL_N, False)])
def test_lateral_push_threshold(force_N, survives):
    """Acceptance 8: a lateral (+y) push of 0.1 s on the trunk at t = 3 s while trotting:
    100 N (an impulse of 10 N·s, Δv ≈ 0.83 m/s on 12.1 kg) is survived, 150 N (15 N·s) is not."""
    push = f'faults=[{{at_s=3.0, kind="push", force_N={force_N}, direction_deg=90.0, duration_s=0.1}}]'
    outcome = simulate("default", push, duration_s=6.0)
    assert (outcome.status == "ok") is survives
    assert outcome.summary["faults"][0]["recovered"] is survives


def test_faults_scenario_lists_every_fault():
    """Acceptance 9: `legsim run faults` has a leg failure, an IMU failure and CAN loss (and a
    push) in one run; its summary lists each with its start and whether the robot recovered."""
    s = simulate("faults").summary
    kinds = [f["kind"] for f in s["faults"]]
    assert {"leg_failure", "imu_failure", "can_loss"} <= set(kinds)
    assert all(f["started_s"] is not None for f in s["faults"])
    assert s["status"] == "ok" and s["recovered"] is True


def test_overheating_fault_raises_the_winding_temperature_and_is_logged():
    """An `overheating` fault of 60 K on the FL leg at 1 s: its windings go from ~25 °C past the
    70 °C rating (seed 000 §5.2), the loop logs an `overheated` event for each of its three joints,
    and the other legs stay cool (the 10 s default trot warms them by a few kelvin only)."""
    outcome = simulate("default", 'faults=[{at_s=1.0, kind="overheating", leg="FL", value=60.0}]', duration_s=2.0)
    events = [e for e in outcome.summary["events"] if e["event"].startswith("overheated")]
    assert sorted(e["target"] for e in events) == ["FL_abad", "FL_hip", "FL_knee"]
    assert all(1.0 <= e["time_s"] <= 1.02 for e in events)
