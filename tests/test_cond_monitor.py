"""The runtime cond(M) monitor (task/quadruped/cond_monitor.py) and its response, the damped numeric IK
(task/quadruped/damped_ik.py), seed 003 §2.3.

cond(M_leg) = λ_max/λ_min of the symmetric 3 × 3 joint block of each leg (numpy's 2-norm
condition number of an SPD matrix). A leg goes above once cond > threshold and comes back once
cond < release·threshold. For a reachable target the walking-branch IK solution is unique, so the
damped solver (converged to 1e-9 m) returns the analytic IK's joints.
"""

import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.core.layout import LEGS
from legsim.sim.rig import assemble
from legsim.sim.loop import run
from legsim.task.chain_ik import chain_fk
from legsim.task.quadruped.cond_monitor import CondMonitor
from legsim.task.quadruped.damped_ik import DampedLegIk, leg_chain
from legsim.task.quadruped.kinematics import leg_fk, leg_ik, reach_limits

LEG_DOFS = np.arange(6, 18).reshape(4, 3)  # a floating base's 6 dofs, then the legs' joints


def synthetic_mass_matrix(conds) -> np.ndarray:
    """(18, 18): trunk block 10·I, each leg's block R·diag(1, 2, c)·Rᵀ (cond = c) with a rotation R."""
    m = 10.0 * np.eye(18)
    rotation, _ = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))
    for dofs, cond in zip(LEG_DOFS, conds):
        m[np.ix_(dofs, dofs)] = 1e-3 * rotation @ np.diag([1.0, 2.0, cond]) @ rotation.T
    return m


def test_the_monitor_switches_with_hysteresis():
    """threshold 100, release 0.8: FL 50 -> 101 (above) -> 90 (stays: above 80) -> 79 (back);
    RR singular (λ_min = 0): inf, above; the others never cross. cond equals numpy's cond."""
    monitor = CondMonitor(LEG_DOFS, 100.0, 0.8)
    history = []
    for fl in (50.0, 101.0, 90.0, 79.0, 85.0):
        m = synthetic_mass_matrix([fl, 3.0, 4.0, 5.0])
        history.append([(c.leg, c.above) for c in monitor.update(m)])
        np.testing.assert_allclose(monitor.cond, [np.linalg.cond(m[np.ix_(d, d)]) for d in LEG_DOFS], rtol=1e-9)
    assert history == [[], [(0, True)], [], [(0, False)], []]
    singular = synthetic_mass_matrix([3.0, 3.0, 3.0, 3.0])
    singular[np.ix_(LEG_DOFS[3], LEG_DOFS[3])] = np.diag([1.0, 1.0, 0.0])
    assert [(c.leg, c.above, c.cond) for c in monitor.update(singular)] == [(3, True, np.inf)]
    with pytest.raises(ValueError):
        CondMonitor(LEG_DOFS, 1.0, 0.8)


def leg_block_cond(rig, qpos, knee: float) -> float:
    plant = rig.plant
    q = qpos.copy()
    q[plant.qpos_idx] = np.tile([0.0, 0.8, knee], 4)
    plant.set_state(q)
    plant.begin_step()
    block = plant.observe(mass_matrix=True).mass_matrix[np.ix_(plant.dof_idx[:3], plant.dof_idx[:3])]
    return float(np.linalg.cond(block))


@pytest.mark.parametrize("sets, low, high", [([], 3.0, 6.5), (["robot.rotor_inertia=0.0"], 9.0, 35.0)])
def test_the_leg_block_grows_ill_conditioned_as_the_knee_straightens(sets, low, high):
    """Default robot, hip 0.8 rad: cond(M_leg) rises monotonically from the folded knee (-2.4 rad)
    to the straight one (-0.02 rad), 3.4 -> 5.9; the rotor inertia reflected on every joint
    (6e-5 kg·m² × 9² = 0.0049 kg·m²) bounds λ_min, so seed 003's 100 is out of reach: without it,
    9.7 -> 33. (The seed's rise from 18 to 218 came with hip flexion; here the hip changes little.)"""
    rig = assemble(load_config("default", sets, None, None)[1])
    qpos = rig.qpos0
    conds = [leg_block_cond(rig, qpos, knee) for knee in (-2.4, -1.8, -1.2, -0.6, -0.2, -0.02)]
    print(f"cond(M_leg) along the knee, {sets}: {np.round(conds, 2)}")
    assert np.all(np.diff(conds) > 0.0)
    assert low < conds[0] and conds[-1] < high


def default_geometry():
    return assemble(load_config("default", ["robot.knee_range_rad=[-2.7, -0.02]"], None, None)[1]).robot.description.legs


def test_the_damped_ik_agrees_on_reachable_targets_and_projects_the_others():
    """Reachable targets, down to 1 mm inside full extension: the damped IK's joints equal the
    analytic IK's (1e-6 rad) and its chain FK equals leg_fk. A target 5 cm beyond reach straight
    below the hip: no NaN, within the joint ranges, and its foot at least as close to the target
    as the analytic IK's radial projection (least squares within the joint ranges)."""
    geo = default_geometry()
    ik = DampedLegIk(geo)
    ik.switched[:] = True
    _, d_max = reach_limits(geo)
    nominal = leg_fk(np.tile([0.0, 0.8, -1.6], (4, 1)), geo)
    for reach in (0.6, 0.9, 0.99, 1.0 - 1e-3 / d_max[0]):
        targets = nominal * reach * d_max[0] / np.linalg.norm(nominal, axis=1, keepdims=True)
        q_analytic, reachable = leg_ik(targets, geo)
        q = q_analytic.copy()
        ik.overwrite(targets, q)
        assert reachable.all()
        np.testing.assert_allclose(q, q_analytic, atol=1e-6)
    for leg in range(4):
        foot, _ = chain_fk(leg_chain(geo, leg), q[leg])
        np.testing.assert_allclose(foot - geo.hip_pos_b[leg], leg_fk(q, geo)[leg], atol=1e-12)
    beyond = nominal.copy()
    beyond[:, 0], beyond[:, 2] = 0.0, -(d_max + 0.05)
    q_analytic, reachable = leg_ik(beyond, geo)
    q = q_analytic.copy()
    ik.overwrite(beyond, q)
    assert not reachable.any() and np.all(np.isfinite(q))
    assert np.all((geo.q_lower <= q + 1e-12) & (q <= geo.q_upper + 1e-12))
    damped_error = np.linalg.norm(leg_fk(q, geo) - beyond, axis=1)
    analytic_error = np.linalg.norm(leg_fk(q_analytic, geo) - beyond, axis=1)
    assert np.all(damped_error <= analytic_error + 1e-9)


def test_a_tall_stand_near_full_extension_switches_every_leg():
    """`stand` at 0.40 m with the knee range opened to -0.02 rad (knees at ≈ -0.63 rad, the legs
    near full extension) and the threshold at 5.5: at the first planner tick each leg's cond(M)
    (5.68) passes it, an event says so and names the damped IK, the legs stay switched, the
    logged <leg>_cond_M columns are the monitor's values, and the robot stands (1.5 s)."""
    cfg = load_config("stand", ["robot.knee_range_rad=[-2.7, -0.02]", "gait.body_height=0.40",
                                "cond_monitor.threshold=5.5"], 0, 1.5)[1]
    outcome = run(cfg, np.random.default_rng(0))
    assert outcome.status == "ok"
    events = [e for e in outcome.summary["events"] if e["event"].startswith("cond(M)")]
    assert [e["target"] for e in events] == list(LEGS) and all(e["time_s"] == 0.0 for e in events)
    assert all("above 5.5: damped numeric IK" in e["event"] for e in events)
    for leg in LEGS:
        logged = outcome.columns[f"{leg}_cond_M"]
        assert np.all(logged > 5.5) and logged.max() < 6.0


def test_a_tall_trot_switches_legs_back_and_forth_with_hysteresis():
    """Trot at 0.34 m, threshold 4.65, release 0.9: stance legs extend (cond up to 4.8), swing legs
    fold (down to 4.05), so legs cross both ways every step. The events are exactly those the
    hysteresis rule gives on the logged FL_cond_M (planner values, each logged twice), and the
    trot tracks as it does without the switch: on reachable targets the damped IK returns the
    analytic joints to its 1e-9 m tolerance (test above), and those last digits grow in the
    closed loop (a few mrad after 0.5 s), so the two trots agree to 5 % of the joint RMSE."""
    sets = ["gait.body_height=0.34", "cond_monitor.release=0.9"]
    switched = run(load_config("default", [*sets, "cond_monitor.threshold=4.65"], 0, 3.0)[1], np.random.default_rng(0))
    plain = run(load_config("default", [*sets, "cond_monitor.damped_ik=false", "cond_monitor.threshold=4.65"], 0, 3.0)[1],
                np.random.default_rng(0))
    assert switched.status == plain.status == "ok"
    c = switched.columns
    planner_ticks = np.isclose(np.mod(c["time_s"] + 1e-9, 0.01), 0.0, atol=1e-6)
    above, expected = False, []
    for t, cond in zip(c["time_s"][planner_ticks], c["FL_cond_M"][planner_ticks]):
        if above != (cond > 4.65 if not above else cond >= 0.9 * 4.65):
            above = not above
            expected.append((round(t, 3), above))
    fl_events = [(round(e["time_s"], 3), "above" in e["event"]) for e in switched.summary["events"]
                 if e["target"] == "FL" and e["event"].startswith("cond(M)")]
    assert len(fl_events) >= 6 and fl_events == expected[: len(fl_events)] and len(expected) == len(fl_events)
    assert switched.summary["joint_rmse_rad"] == pytest.approx(plain.summary["joint_rmse_rad"], rel=0.05)
    assert all("damped" not in e["event"] and "analytic" not in e["event"]
               for e in plain.summary["events"] if e["event"].startswith("cond(M)"))
