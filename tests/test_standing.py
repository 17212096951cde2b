"""Acceptance 2 (issue 2): the default quadruped stands on its four feet.

From the standing pose ``rig.qpos0`` (level trunk, feet on the ground at the predicted static penetration), the
joint PID holds the initial joint angles with the gravity feed-forward of all four feet in stance,
for 1 s at the default 1 ms physics step. At rest the trunk does not accelerate, so Newton gives

    Σ_feet F_z = m·g                       (m: total mass, g = 9.81 m/s²), within 1 %,

and, the normal force being k·δ + c·δ̇ with δ̇ = 0 at rest, Σ k·δ_i = m·g, i.e. the mean
penetration of the four feet is

    mean(δ) = m·g / (4k)                   (≈ 0.247 mm for 12.1 kg, k = 1.2e5 N/m), within 10 %.

The check also requires that MuJoCo's own contacts (trunk, thighs, shanks) carry nothing (ncon = 0)
and that the trunk stays at the commanded height, so the weight really rests on the contact layer.
"""

import numpy as np
import pytest

from legsim.control.base import JointFeedback, JointReference
from legsim.control.feedforward import GRAVITY, gravity_feedforward
from legsim.core.config import Config
from legsim.core.layout import LEGS
from legsim.sim.rig import assemble

DURATION_S = 1.0
WINDOW_S = 0.2  # the last 0.2 s count as settled


@pytest.fixture(scope="module")
def standing():
    cfg = Config()
    rig = assemble(cfg)
    plant = rig.plant
    qpos = rig.qpos0
    plant.set_state(qpos)
    controller = rig.controller
    controller.reset()
    q_hold = qpos[plant.qpos_idx].copy()
    ref, fb = JointReference.zeros(len(q_hold)), JointFeedback.zeros(len(q_hold))
    ref.q[:] = q_hold
    fb.q[:] = q_hold
    stance = np.ones(4, dtype=bool)
    n_steps = round(DURATION_S / cfg.sim.physics_dt)
    foot_sites = [plant.model.site(f"{leg}_foot").id for leg in LEGS]
    radius = rig.robot.description.legs.foot_radius
    force_z, depth, geo_depth, trunk_z, ncon = [], [], [], [], []
    for _ in range(n_steps):
        plant.begin_step()
        state = plant.observe()
        ff = gravity_feedforward(state.bias, state.foot_jac_w, stance, rig.robot.description.total_mass, plant.dof_idx)
        fb.qd[:] = (state.q - fb.q) / cfg.sim.physics_dt  # the loop's backward difference
        fb.q[:] = state.q
        plant.finish_step(controller.step(ref, fb, ff))
        force_z.append(plant.contact_force_w[:, 2].sum())
        depth.append(plant.depth.copy())
        # penetration from the geometry itself: foot radius minus the foot centre's height
        geo_depth.append(radius - plant.data.site_xpos[foot_sites, 2])
        trunk_z.append(plant.data.qpos[2])
        ncon.append(plant.data.ncon)
    window = round(WINDOW_S / cfg.sim.physics_dt)
    return {
        "cfg": cfg,
        "mass": rig.robot.description.total_mass,
        "force_z": np.array(force_z)[-window:],
        "depth": np.array(depth)[-window:],
        "geo_depth": np.array(geo_depth)[-window:],
        "trunk_z": np.array(trunk_z),
        "ncon": np.array(ncon),
        "mode": plant.contact.mode.copy(),
    }


def test_total_vertical_foot_force_is_weight(standing):
    """Σ F_z = m·g within 1 %, at every step of the settled window (measured ≈ 118.6 N vs 118.7 N)."""
    weight = standing["mass"] * GRAVITY
    np.testing.assert_allclose(standing["force_z"], weight, rtol=0.01)
    assert np.all(standing["mode"] != 0)  # all four feet in contact
    assert standing["ncon"].max() == 0  # no MuJoCo contact shares the load


def test_mean_penetration_is_weight_over_four_k(standing):
    """mean(δ) = m·g / (4k) within 10 % (measured ≈ 0.2471 mm vs 0.2473 mm), δ_i = r − z_i from
    the foot centres' heights z_i (flat ground), and the same for the plant's reported depth."""
    expected = standing["mass"] * GRAVITY / (4 * standing["cfg"].contact.stiffness)
    assert standing["geo_depth"].mean() == pytest.approx(expected, rel=0.10)
    assert standing["depth"].mean() == pytest.approx(expected, rel=0.10)
    assert np.all(standing["geo_depth"] > 0.0)


def test_trunk_holds_its_height(standing):
    """The trunk stays within 5 mm of gait.body_height: it stands, it does not sag or bounce."""
    body_height = standing["cfg"].gait.body_height
    np.testing.assert_allclose(standing["trunk_z"], body_height, atol=5e-3)
