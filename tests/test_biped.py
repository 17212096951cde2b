"""The biped: model against its kinematics, standing, the 20 s walk, seeds, the 5° slope, pushes.

Budget: about 50 s of simulated time in all (the 20 s walk once, the rest short)."""

import mujoco
import numpy as np
import pytest

from legsim.app.scenarios import build_robot_config, load_config, read_scenario
from legsim.core.constants import GRAVITY
from legsim.core.layout import BIPED
from legsim.sim.loop import run
from legsim.sim.rig import assemble
from legsim.task.biped.ik import leg_fk


def _run(scenario: str, duration_s: float, sets=(), seed: int = 0):
    _, cfg = load_config(scenario, list(sets), seed, duration_s)
    return run(cfg, np.random.default_rng(seed))


def test_model_matches_the_task_kinematics_and_mass():
    """MuJoCo's sole-corner sites = leg_fk's sole pose + corner offsets (the IK's model is the
    plant's), and the default biped weighs 5 kg (Nao class)."""
    rig = assemble(load_config("biped", [], None, 1.0)[1])
    m, d, plant = rig.plant.model, rig.plant.data, rig.plant
    q = np.random.default_rng(3).uniform(-0.3, 0.3, 12)
    q[[3, 9]] = 0.8
    d.qpos[:] = 0.0
    d.qpos[2], d.qpos[3] = 1.0, 1.0
    d.qpos[plant.qpos_idx] = q
    mujoco.mj_forward(m, d)
    for leg in range(2):
        sole, rot = leg_fk(q[6 * leg:6 * leg + 6], rig.robot.description.legs, leg)
        ankle = sole + rot @ [0.0, 0.0, rig.robot.description.legs.ankle_height]
        expected = ankle + rig.robot.description.sole_corners() @ rot.T + [0.0, 0.0, 1.0]
        np.testing.assert_allclose(d.site_xpos[plant.site_ids[4 * leg:4 * leg + 4]], expected, atol=1e-12)
    assert np.isclose(rig.robot.description.total_mass, 5.0)
    assert np.isclose(m.body_subtreemass[m.body("trunk").id], 5.0)


def test_stands_with_weight_on_both_feet():
    """biped_stand: no fall, torso height steady, ΣF_z = m g (±2 %) split between the feet, the
    ZMP inside the support polygon all the time."""
    out = _run("biped_stand", 2.0)
    assert out.status == "ok"
    c = out.columns
    late = c["time_s"] > 1.0
    left, right = c["L_foot_force_w_z_N"][late], c["R_foot_force_w_z_N"][late]
    np.testing.assert_allclose(left + right, 5.0 * GRAVITY, rtol=0.02)
    assert np.all(np.abs(left - right) < 0.2 * 5.0 * GRAVITY)
    assert np.ptp(c["base_pos_w_z_m"][late]) < 1e-3
    assert out.summary["zmp_inside_fraction"] == 1.0


def test_walks_20_s():
    """`legsim run biped`, every realism model of the biped on (encoders, IMU and its bus, the
    EKF attitude estimator and velocity KF the walker's COM comes from): ≥ 2.5 m in 20 s at 0.15 m/s without
    falling; measured ZMP inside the support polygon (≥ 2 mm from its edge, sampled at 200 Hz) ≥ 99 %
    of the time (99.5 % at seed 0, as with the ideal sensors of `--set
    estimation.estimator="ground_truth"`, test below)."""
    out = _run("biped", 20.0)
    assert out.status == "ok", out.message
    s = out.summary
    assert s["estimator"] == "ekf" and s["distance_m"] >= 2.5
    assert s["zmp_inside_fraction"] >= 0.99
    assert abs(out.columns["base_pos_w_y_m"][-1]) < 0.25  # no sideways drift worth the name
    # the comparison table's columns: CoT = E / (m g d), torque statistics as the quadruped's
    assert s["cost_of_transport"] == pytest.approx(s["energy_J"] / (s["total_mass_kg"] * 9.81 * s["distance_m"]), rel=1e-3)
    assert 0.0 <= s["torque_saturation_frac"] < 0.05 and 0.0 < s["torque_variation_Nm_per_s"] < 1e4
    assert 0.0 < s["roll_rms_deg"] <= s["roll_max_deg"] < 10.0 and 0.0 < s["pitch_rms_deg"] <= s["pitch_max_deg"] < 10.0
    assert s["safety_events"] == []  # the scenario's safety monitor (on) never tripped


def test_safety_monitor_names_the_biped_joint_it_trips_on():
    """A joint speed limit of 0.3 rad/s, below what even settling onto the feet needs: the monitor
    trips after 3 consecutive control ticks over it and its event names one of the biped's joints."""
    _, cfg = load_config("biped", ["control.safety.speed_limit_rad_s=0.3"], None, 3.0)
    events = run(cfg, np.random.default_rng(0)).summary["safety_events"]
    assert len(events) == 1 and 0.0 < events[0]["time_s"] < 3.0
    joint = events[0]["reason"].split()[0]
    assert joint in BIPED.joint_names and "consecutive" in events[0]["reason"], events


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_walks_over_seeds(seed):
    """Sensor noise and bias from four other seeds: 4 s of walking on the estimate, no fall, speed
    ≥ 80 % of the command after the start, ZMP inside ≥ 99 %."""
    out = _run("biped", 4.0, seed=seed)
    assert out.status == "ok", out.message
    assert out.summary["distance_m"] >= 0.8 * 0.15 * (4.0 - 0.5 - 0.6)  # start 0.5 s, ~0.6 s of set-off
    assert out.summary["zmp_inside_fraction"] >= 0.99


def test_walks_on_ideal_sensors_with_the_zmp_inside():
    """Ground truth for the walker and ideal encoders: 4 s, ZMP inside ≥ 99 %."""
    out = _run("biped", 4.0, ['estimation.estimator="ground_truth"', "sensors.encoder.enabled=false"])
    assert out.status == "ok" and out.summary["zmp_inside_fraction"] >= 0.99


def test_walks_up_the_5_degree_slope():
    """biped_slope: 6 s up 5°, no fall; the torso climbs Δz = Δx·tan 5° (±10 %)."""
    out = _run("biped_slope", 6.0)
    assert out.status == "ok", out.message
    c = out.columns
    dx, dz = c["base_pos_w_x_m"][-1] - c["base_pos_w_x_m"][0], c["base_pos_w_z_m"][-1] - c["base_pos_w_z_m"][0]
    assert dx > 0.5
    assert np.isclose(dz, dx * np.tan(np.deg2rad(5.0)), rtol=0.1)


def _pushed(force_n: float):
    _, raw = read_scenario("biped_push")
    raw["faults"][0]["force_N"] = force_n
    raw["sim"]["duration_s"] = 4.5
    cfg = build_robot_config(raw)
    return run(cfg, np.random.default_rng(0))


def test_survives_a_10_N_push_and_falls_at_25_N():
    """Lateral push for 0.1 s at 3 s while walking: 10 N (1 N·s) is survived, 25 N (2.5 N·s) is not
    (threshold between 12.5 and 15 N: docs/biped.md)."""
    assert _pushed(10.0).status == "ok"
    assert _pushed(25.0).status == "fell"
