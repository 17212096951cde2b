"""Acceptance 7 (issue 4): the default robot walks the terrain scenarios without falling, and on
soft ground it stands at the sinkage of its weight.

Each walk is the built-in scenario (10 s, 0.3 m/s after 0.5 s at rest and a 1 s ramp: ≈ 2.7 m commanded; the
planner knows the ground height under each foothold, ``terrain.perception``):

- slope: up a 10° plane, and down it (``terrain.slope_azimuth_deg = 180``): the trunk's height
  change is its x travel · tan(±10°) (it stays body_height above the plane);
- stairs: 5 steps of 5 cm: it ends on the landing, the trunk ≈ 0.25 m higher;
- rough: fractal ground of 2 cm peak amplitude from x = 0.6 m on: it crosses > 2 m of it;
- soft: soft_ground (k = 1e4 N/m).

Standing on soft ground (joint PID holding the standing pose, all four feet in stance, 1 s): the
mean penetration is m g / (4 k) = 12.1·9.81/(4·1e4) = 2.97 mm, within 10 %.
"""

import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.control.base import JointFeedback, JointReference
from legsim.control.feedforward import GRAVITY, gravity_feedforward
from legsim.sim.rig import assemble
from legsim.sim.loop import run

MIN_TRAVEL_M = 1.8  # of ≈ 2.7 m commanded (0.5 s calibration at rest, 1 s ramp)


def _walk(scenario: str, *sets: str):
    _, cfg = load_config(scenario, list(sets), None, None)
    outcome = run(cfg, np.random.default_rng(0))
    assert outcome.status == "ok", outcome.message
    c = outcome.columns
    return cfg, c["base_pos_w_x_m"], c["base_pos_w_z_m"]


@pytest.mark.parametrize("azimuth_deg, sign", [(0.0, 1.0), (180.0, -1.0)])
def test_walks_up_and_down_a_10_degree_slope(azimuth_deg, sign):
    cfg, x, z = _walk("slope", f"terrain.slope_azimuth_deg={azimuth_deg}")
    assert cfg.terrain.slope_deg == 10.0
    assert x[-1] - x[0] > MIN_TRAVEL_M
    climb = sign * (x[-1] - x[0]) * np.tan(np.deg2rad(10.0))
    assert z[-1] - z[0] == pytest.approx(climb, abs=0.03)


@pytest.mark.parametrize("seed", [0, 1])
def test_climbs_five_stairs(seed):
    """With all realism on (the built-in scenario as it is), at two seeds: it ends on the landing."""
    _, cfg = load_config("stairs", [], seed, None)
    outcome = run(cfg, np.random.default_rng(seed))
    assert outcome.status == "ok", outcome.message
    x, z = outcome.columns["base_pos_w_x_m"], outcome.columns["base_pos_w_z_m"]
    s = cfg.terrain.stairs
    assert (s.count, s.rise) == (5, 0.05)
    top = s.start_x + (s.count - 1) * s.run
    assert x[-1] > top + 0.3  # the whole robot (0.38 m between hips) past the last riser
    assert z[-1] - z[0] == pytest.approx(s.count * s.rise, abs=0.03)


def test_crosses_rough_ground():
    cfg, x, _ = _walk("rough")
    assert cfg.terrain.rough.amplitude == 0.02
    assert x[-1] - cfg.terrain.rough.start_x > MIN_TRAVEL_M


def test_walks_on_soft_ground():
    cfg, x, _ = _walk("soft")
    assert cfg.contact.stiffness == 1e4
    assert x[-1] - x[0] > MIN_TRAVEL_M


def test_stands_on_soft_ground_at_m_g_over_4k():
    _, cfg = load_config("soft", [], None, None)
    rig = assemble(cfg)
    plant, controller = rig.plant, rig.controller
    qpos = rig.qpos0
    plant.set_state(qpos)
    controller.reset()
    hold = qpos[plant.qpos_idx].copy()
    ref, fb = JointReference.zeros(hold.size), JointFeedback.zeros(hold.size)
    ref.q[:], fb.q[:] = hold, hold
    stance = np.ones(4, dtype=bool)
    depth = []
    for _ in range(1000):
        plant.begin_step()
        state = plant.observe()
        ff = gravity_feedforward(state.bias, state.foot_jac_w, stance, rig.robot.description.total_mass, plant.dof_idx)
        fb.qd[:] = (state.q - fb.q) / cfg.sim.physics_dt
        fb.q[:] = state.q
        plant.finish_step(controller.step(ref, fb, ff))
        depth.append(plant.depth.copy())
    expected = rig.robot.description.total_mass * GRAVITY / (4 * cfg.contact.stiffness)
    assert np.mean(depth[-200:]) == pytest.approx(expected, rel=0.10)
