"""What a user checks after `legsim run --robot ...`: the imported Unitree A1 stands and trots
with nothing but the defaults legsim derives from its URDF, and each zoo robot trots its
default scenario: the A1 for the full 5 s standing and 10 s trotting of the acceptance, the zoo
robots for 5 s each."""

from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from legsim.app.scenarios import load_config
from legsim.sim.loop import run
from legsim.sim.robots.registry import import_robot
from legsim.task import chain_ik
from robot_files import quadruped_urdf, write

A1 = str(Path(pybullet_data.getDataPath()) / "a1" / "a1.urdf")
STAND_S, TROT_S, ZOO_S = 5.0, 10.0, 5.0  # [s] simulated


def simulate(*sets: str):
    _, cfg = load_config("default", list(sets), None, None)
    return cfg, run(cfg, np.random.default_rng(cfg.sim.seed))


@pytest.fixture(scope="module")
def a1_stand():
    return simulate(f"robot.source={A1!r}", 'gait.kind="stand"', f"sim.duration_s={STAND_S}")


@pytest.fixture(scope="module")
def a1_trot():
    return simulate(f"robot.source={A1!r}", "command.vx=0.4", f"sim.duration_s={TROT_S}")


def test_a1_stands_at_its_derived_height(a1_stand):
    """body_height = foot radius + 0.625 (thigh + shank) = 0.02 + 0.625·0.4 = 0.27 m; the trunk
    holds it within 1.5 cm, level within 2°, and does not drift."""
    cfg, outcome = a1_stand
    assert cfg.gait.body_height == pytest.approx(0.02 + 0.625 * 0.4)
    assert outcome.status == "ok"
    height = outcome.columns["base_height_m"]
    settled = outcome.columns["time_s"] > 0.5
    assert np.abs(height[settled] - cfg.gait.body_height).max() < 0.015
    assert outcome.summary["roll_max_deg"] < 2 and outcome.summary["pitch_max_deg"] < 2
    assert outcome.summary["displacement_m"] < 0.05


def test_a1_trots_at_0_4_mps(a1_trot):
    """Commanded 0.4 m/s after a 1 s ramp: it does not fall and keeps at least 80 % of the
    (ramped) commanded speed on average."""
    _, outcome = a1_trot
    s = outcome.summary
    assert outcome.status == "ok" and not s["fell"]
    assert s["mean_speed_mps"] > 0.8 * s["commanded_speed_mps"]
    assert s["roll_max_deg"] < 10 and s["pitch_max_deg"] < 10


@pytest.mark.parametrize("robot", ["small", "large"])
def test_zoo_robot_trots_its_default_scenario(robot):
    """The pack's own command speed, gait and gains (builtin:quadruped is the default robot of
    test_trot.py): no fall, at least 70 % of the commanded speed."""
    cfg, outcome = simulate(f'robot.source="builtin:{robot}"', f"sim.duration_s={ZOO_S}")
    s = outcome.summary
    assert outcome.status == "ok" and not s["fell"], outcome.message
    assert s["mean_speed_mps"] > 0.7 * s["commanded_speed_mps"]
    assert s["total_mass_kg"] == pytest.approx({"small": 2.0, "large": 30.8}[robot])


def test_robot_of_another_leg_layout_trots_on_the_numeric_ik(tmp_path, monkeypatch):
    """The hip pitch axis 3 cm below the abad axis: not the analytic abad-hip-knee leg (whose
    hip axis meets the abad axis; a thigh slanted at q = 0 is one since legsim turns its zero),
    so FK, Jacobians and IK run on the measured chain (damped least squares). During a 3 s trot
    every IK call, warm-started from the last solution, converges in at most 20 steps."""
    path = write(tmp_path, "dropped.urdf", quadruped_urdf(hip_drop=0.03))
    steps = []
    solve = chain_ik.chain_ik

    def counted(*args, **kwargs):
        q, ok, n = solve(*args, **kwargs)
        steps.append(n if ok else np.inf)
        return q, ok, n

    monkeypatch.setattr(chain_ik, "chain_ik", counted)
    cfg, outcome = simulate(f"robot.source={str(path)!r}", "command.vx=0.4", "sim.duration_s=3.0")
    assert not import_robot(str(path), cfg.robot_file).desc.legs.analytic
    assert outcome.status == "ok" and not outcome.summary["fell"]
    assert outcome.summary["mean_speed_mps"] > 0.8 * outcome.summary["commanded_speed_mps"]
    assert len(steps) > 3000 and max(steps) <= 20
    print(f"numeric IK: {len(steps)} solves, worst {max(steps)} steps, mean {np.mean(steps):.2f}")
