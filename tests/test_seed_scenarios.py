"""The seeds' own parameter sets as built-in scenarios (docs/seeds.md): each loads
with the seed's values, and seed 000's robot — 5 ms driver lag, R 2.3 Ω motor — trots on the
scenario's re-tuned gains."""

import math

import numpy as np
import pytest

from legsim.app.scenarios import builtin_scenarios, load_config
from legsim.sim.loop import run

SEED_SCENARIOS = ("seed000", "seed001")


@pytest.mark.parametrize("name", SEED_SCENARIOS)
def test_seed_scenarios_are_listed_and_load(name):
    assert name in builtin_scenarios() and builtin_scenarios()[name]
    assert load_config(name, [], None, None)[0] == name


def test_seed000_holds_the_seed_000_values():
    """Seed 000 §2.3, §3.1.2, §3.1.3, §3.1.5, §3.2.4, §5.5, as a user reads them in `legsim config seed000`."""
    _, cfg = load_config("seed000", [], None, None)
    m = cfg.motor
    assert (m.resistance, m.kt, m.ke, m.inductance, m.supply_voltage) == (2.3, 0.15, 0.15, 0.5e-3, 24.0)
    assert cfg.actuator.driver.current_lag_s == 0.005
    c = cfg.contact
    assert (c.stiffness, c.damping, c.mu_static, c.mu_dynamic) == (1.2e5, 1200.0, 1.2, 0.8)
    gyro, accel = cfg.sensors.imu.gyro, cfg.sensors.imu.accel
    # Simulink's band-limited white noise of power P has the density sqrt(P): 0.001 (deg/s)^2/Hz, 1e-4 (m/s^2)^2/Hz
    assert gyro.noise_density == pytest.approx(math.radians(math.sqrt(0.001)), rel=1e-12)
    assert accel.noise_density == pytest.approx(math.sqrt(1e-4), rel=1e-12)
    assert gyro.range_rad_s == pytest.approx(math.radians(200.0)) and accel.scale_factor == 1.005
    assert cfg.sensors.encoder.resolution_bits == 14 and cfg.buses.command.delay_s == 1.2e-3
    assert (cfg.sim.physics_dt, cfg.sim.control_dt) == (0.001, 0.001)


def test_seed001_is_the_biped_on_seed_001_ground():
    """Seed 001 §3.3: 1.2e5 N/m, 180 N·s/m (damping ratio 0.35) under the soles; §5.2: the stiffness
    ramped in over the first 2 mm; the biped's own seed 001 values (§3.1, §3.2, §3.4) unchanged."""
    _, cfg = load_config("seed001", [], None, None)
    assert cfg.robot.source == "builtin:biped" and cfg.control.joint == "fopid"
    assert (cfg.contact.stiffness, cfg.contact.damping, cfg.contact.transition_depth) == (1.2e5, 180.0, 0.002)
    assert (cfg.biped.inductance, cfg.biped.torso_com_offset_z) == (0.015, -0.032)
    f = cfg.actuator.friction
    assert (f.static_torque, f.coulomb_torque, f.viscous) == (0.35, 0.12, 0.008)
    assert (cfg.control.fopid.mu, cfg.control.fopid.memory) == (0.85, 100)


def test_seed000_trots_on_its_retuned_gains():
    """4 s closed loop at seed 0, every realism model on and the seed's 5 ms driver lag: it trots
    (no fall, at least 60 % of the commanded distance) and tracks its joints to 35 mrad."""
    _, cfg = load_config("seed000", [], 0, 4.0)
    summary = run(cfg, np.random.default_rng(cfg.sim.seed)).summary
    assert summary["status"] == "ok" and not summary["fell"]
    assert summary["mean_speed_mps"] > 0.6 * summary["commanded_speed_mps"]
    assert summary["joint_rmse_rad"] < 0.035
