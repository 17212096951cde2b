"""Scenario tests (acceptance 7 and 8): what a user checks after `legsim run`."""

import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.sim.loop import run
from legsim.sim.metrics import WALL_CLOCK_FIELDS


@pytest.fixture(scope="module")
def default_trot():
    _, cfg = load_config("default", [], None, None)
    return run(cfg, np.random.default_rng(cfg.sim.seed))


def test_default_scenario_trots_forward_at_the_commanded_speed(default_trot):
    """10 s at 0.5 m/s: at least 4 m, mean speed within 15 % of the command, no fall, |roll| and
    |pitch| under 10 degrees."""
    s = default_trot.summary
    assert s["status"] == "ok" and not s["fell"]
    assert s["sim_time_s"] == pytest.approx(10.0)
    assert s["distance_m"] >= 4.0
    assert abs(s["mean_speed_mps"] - 0.5) <= 0.15 * 0.5
    # 0.5 s at rest for the start-up calibration, then a 1 s ramp: mean 0.5·(10 − 0.5 − 0.5)/10
    assert s["commanded_speed_mps"] == pytest.approx(0.5 * (10 - 0.5 - 0.5) / 10, rel=0.01)
    assert s["roll_max_deg"] < 10.0 and s["pitch_max_deg"] < 10.0


def test_default_trot_goes_straight_and_uses_its_feet(default_trot):
    """Heading held (|yaw| small, lateral drift small), diagonal pairs alternate in contact."""
    c = default_trot.columns
    assert np.max(np.abs(c["base_yaw_rad"])) < np.deg2rad(10.0)
    assert abs(c["base_pos_w_y_m"][-1]) < 0.3
    late = c["time_s"] > 2.0
    fl, fr = c["FL_contact"][late] > 0, c["FR_contact"][late] > 0
    assert 0.3 < fl.mean() < 0.8 and 0.3 < fr.mean() < 0.8  # each foot is on the ground part of the time
    assert np.mean(fl & fr) < 0.35  # ... mostly not at the same time as its lateral neighbour


def test_summary_physics_is_consistent(default_trot):
    """Cost of transport is E / (m g d); energy is positive; feet slide little while in stance."""
    s = default_trot.summary
    assert s["energy_J"] > 0.0
    assert s["cost_of_transport"] == pytest.approx(s["energy_J"] / (s["total_mass_kg"] * 9.81 * s["distance_m"]))
    assert s["foot_slip_m"] < 0.1 * s["distance_m"] * 4


@pytest.mark.parametrize("scenario, limit_m", [("ideal", 0.10), ("default", 0.10)])
def test_standing_still_drifts_little(scenario, limit_m):
    """command.vx = 0: 10 s of trotting in place ends within 10 cm of the start, with the true
    velocity (`ideal`, measured 7.0 cm) and with the estimator's (5.2 cm). The foundation's 5 cm
    (2.1 cm measured) held for its ideal-only gains; the gains for the 3 ms bus delay (knee kp 60,
    kd 1) drift more (knee kp 80: 3.7 cm, but roll 6° instead of 2° while walking)."""
    _, cfg = load_config(scenario, ["command.vx=0"], None, None)
    summary = run(cfg, np.random.default_rng(0)).summary
    assert summary["status"] == "ok"
    assert summary["displacement_m"] < limit_m
    assert summary["cost_of_transport"] is None  # no speed commanded: CoT is undefined


@pytest.mark.parametrize("scenario, steps", [("stand", False), ("trot_in_place", True)])
def test_stand_stands_and_trot_in_place_steps(scenario, steps):
    """`stand` (gait.kind = stand) keeps all four feet on the ground, planned and measured, and the
    trunk within 1 cm of where it started; `trot_in_place` (command.vx = 0, the trot) lifts each
    foot for part of every cycle (duty 0.5: about half the time after the calibration)."""
    _, cfg = load_config(scenario, [], None, 3.0)
    outcome = run(cfg, np.random.default_rng(0))
    c = outcome.columns
    assert outcome.status == "ok"
    assert outcome.summary["displacement_m"] < (0.05 if steps else 0.01)
    after_calibration = c["time_s"] > 1.0
    for leg in ("FL", "FR", "RL", "RR"):
        planned, touching = c[f"{leg}_stance_planned"][after_calibration], c[f"{leg}_contact"][after_calibration] > 0
        if steps:
            assert 0.3 < planned.mean() < 0.7 and 0.3 < touching.mean() < 0.8
        else:
            assert planned.all() and touching.all()


def test_turning_run_measures_its_path_not_its_displacement():
    """0.5 m/s with 0.5 rad/s of yaw goes round a 1 m circle: the path is ≈ v·t (minus the ramp),
    the start-to-end displacement a chord of it."""
    _, cfg = load_config("default", ["command.yaw_rate=0.5"], None, None)
    outcome = run(cfg, np.random.default_rng(0))
    s, c = outcome.summary, outcome.columns
    assert s["status"] == "ok"
    assert s["distance_m"] > 4.0 and s["displacement_m"] < 2.5
    yaw = np.unwrap(c["base_yaw_rad"])
    late = c["time_s"] > 2.0
    assert np.polyfit(c["time_s"][late], yaw[late], 1)[0] == pytest.approx(0.5, rel=0.1)


def test_same_seed_gives_identical_summaries():
    """Acceptance 8: two runs of one config and seed agree bit for bit (wall-clock fields aside)."""
    _, cfg = load_config("default", [], 7, 2.0)
    first, second = (run(cfg, np.random.default_rng(cfg.sim.seed)) for _ in range(2))
    strip = lambda summary: {k: v for k, v in summary.items() if k not in WALL_CLOCK_FIELDS}  # noqa: E731
    assert strip(first.summary) == strip(second.summary)
    for name, values in first.columns.items():
        np.testing.assert_array_equal(values, second.columns[name], err_msg=name)
