"""Numeric leg IK (damped least squares, task/chain_ik.py) against the analytic IK of the
default robot, and its warm-started iteration count on an imported leg (the A1's) during a trot."""

from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from legsim.app.scenarios import load_config
from legsim.core.layout import N_LEGS
from legsim.physics.model.import_file import zero_pose
from legsim.sim.rig import assemble
from legsim.sim.robots.quadruped import trot_planner
from legsim.sim.robots.registry import import_robot
from legsim.task.chain_ik import LegChain, chain_fk, chain_ik
from legsim.task.quadruped.kinematics import leg_fk, leg_ik

A1 = Path(pybullet_data.getDataPath()) / "a1" / "a1.urdf"


def chains(anchor_b, axis_b, foot_b, geo) -> list[LegChain]:
    """One LegChain per leg from the (12, 3) anchors and axes and (4, 3) feet at q = 0."""
    a, x = anchor_b.reshape(N_LEGS, 3, 3), axis_b.reshape(N_LEGS, 3, 3)
    return [LegChain(a[i], x[i], foot_b[i], geo.q_lower[i], geo.q_upper[i]) for i in range(N_LEGS)]


@pytest.fixture(scope="module")
def default_robot():
    """The default robot's legs as MuJoCo builds them (not from the analytic formulas)."""
    _, cfg = load_config("default", [], None, None)
    rig = assemble(cfg)
    pose = zero_pose(rig.plant.model)
    return rig.robot.description.legs, chains(pose.anchor_b, pose.axis_b, pose.foot_b, rig.robot.description.legs)


def test_chain_fk_matches_analytic_fk(default_robot):
    """p(q) of the product of exponentials = leg_fk's closed form + the hip position, and the
    Jacobian = the finite difference (p(q + h e_j) − p(q − h e_j)) / 2h."""
    geo, legs = default_robot
    rng = np.random.default_rng(3)
    q = rng.uniform([-0.5, -0.5, -2.4], [0.5, 1.2, -0.7], size=(N_LEGS, 3))
    analytic = leg_fk(q, geo) + geo.hip_pos_b
    for i, chain in enumerate(legs):
        foot, jac = chain_fk(chain, q[i])
        np.testing.assert_allclose(foot, analytic[i], atol=1e-12)
        h = 1e-6
        numeric = np.stack([(chain_fk(chain, q[i] + h * e)[0] - chain_fk(chain, q[i] - h * e)[0]) / (2 * h)
                            for e in np.eye(3)], axis=1)
        np.testing.assert_allclose(jac, numeric, atol=1e-8)


def test_numeric_ik_agrees_with_analytic_within_1e6_m(default_robot):
    """From a fixed neutral start the numeric foot lands within 1e-6 m of the target in the
    analytic FK (a leg has two abad branches, so q may differ); started within 0.2 rad of the
    analytic solution (a warm start) it finds that same q."""
    geo, legs = default_robot
    rng = np.random.default_rng(7)
    q_true = rng.uniform([-0.5, -0.5, -2.4], [0.5, 1.2, -0.7], size=(50, N_LEGS, 3))
    for q_set in q_true:
        target = leg_fk(q_set, geo) + geo.hip_pos_b
        q_analytic, reachable = leg_ik(target - geo.hip_pos_b, geo)
        assert reachable.all()
        for i, chain in enumerate(legs):
            q_cold, ok, _ = chain_ik(chain, target[i], np.array([0.0, 0.7, -1.4]))
            assert ok
            cold_foot = leg_fk(np.tile(q_cold, (N_LEGS, 1)), geo)[i] + geo.hip_pos_b[i]
            assert np.linalg.norm(cold_foot - target[i]) < 1e-6  # [m]
            q_warm, ok, _ = chain_ik(chain, target[i], q_analytic[i] + rng.uniform(-0.2, 0.2, 3))
            assert ok
            np.testing.assert_allclose(q_warm, q_analytic[i], atol=1e-6)


def test_unreachable_target_is_reported(default_robot):
    """A foot 1 m below the hip: beyond thigh + shank = 0.4 m."""
    geo, legs = default_robot
    target = geo.hip_pos_b[0] + np.array([0.0, 0.08, -1.0])
    _, ok, steps = chain_ik(legs[0], target, np.array([0.0, 0.7, -1.4]))
    assert not ok and steps == 100


def test_numeric_ik_on_the_a1_converges_in_20_steps_during_a_trot():
    """The trot planner's foot targets for 4 s at 0.4 m/s (planner ticks, 100 Hz), solved on the
    A1 legs as imported, each from the last solution: worst case <= 20 LM steps to 1e-9 m."""
    _, cfg = load_config("default", [f"robot.source={str(A1)!r}", "command.vx=0.4"], None, None)
    desc = import_robot(str(A1), cfg.robot_file).desc
    geo = desc.legs
    legs = chains(desc.anchor_b, desc.axis_b, desc.foot_b, geo)
    planner = trot_planner(cfg, desc)
    dt = cfg.sim.planner_dt
    q_last, _ = leg_ik(planner.nominal_h - geo.hip_pos_b, geo)
    worst, ticks = 0, round(4.0 / dt)
    for k in range(ticks):
        command = np.array([0.4 * min(1.0, k * dt / cfg.command.ramp_s), 0.0, 0.0])
        plan = planner.update(k * dt, command, 0.0, command)
        q_analytic, _ = leg_ik(plan.foot_h - geo.hip_pos_b, geo)
        for i, chain in enumerate(legs):
            q_last[i], ok, steps = chain_ik(chain, plan.foot_h[i], q_last[i])
            assert ok
            worst = max(worst, steps)
        np.testing.assert_allclose(q_last, q_analytic, atol=1e-6)
    assert worst <= 20
    print(f"worst case {worst} LM steps over {ticks} planner ticks x 4 legs")
