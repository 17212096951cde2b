"""gravity_feedforward (control/feedforward.py) against the static floating-base balance.

Floating-base dynamics M q̈ + b = S τ + Σ_i J_iᵀ F_i (b = C q̇ + G, S selects the 12 joint dofs).
The feed-forward puts an equal share of the weight on each stance foot,

    F_i = (m g / n_stance)·ẑ   (i in stance),   τ_ff = b_j - Σ_(i in stance) J_(i,j,z)ᵀ·m g / n_stance,

where J_(i,j,z) is row z (world) of foot i's contact-point Jacobian restricted to the joint columns.
"""

import mujoco
import numpy as np
import pytest

from legsim.control.feedforward import GRAVITY, force_feedforward_into, gravity_feedforward
from legsim.core.config import Config
from legsim.sim.rig import assemble

STANCE_SETS = [
    (True, True, True, True),
    (True, False, False, True),  # trot pair FL + RR
    (False, True, True, True),
    (False, False, True, False),
]


def expected_feedforward(bias, jac, stance, mass, dofs):
    """τ = b_j - Σ_(i in stance) J_(i,j,z)ᵀ·m g / n_stance, written out as a loop over legs."""
    tau = bias[dofs].astype(float).copy()
    n = sum(stance)
    for i, on in enumerate(stance):
        if on:
            tau -= jac[i, 2, dofs] * mass * GRAVITY / n
    return tau


# -- (a), (b) hand-built cases ----------------------------------------------------------------
@pytest.mark.parametrize("stance", STANCE_SETS)
def test_hand_built_case_matches_formula(stance):
    """Random Jacobians (4, 3, 18) and bias (18,), joint dofs in a permuted order (so a plain
    slice [6:18] would not do); τ = b_j - Σ_stance J_(i,j,z)ᵀ m g / n_stance to 1e-12.
    The x and y rows are filled too: only row z may enter."""
    rng = np.random.default_rng(7)
    nv, mass = 18, 12.1
    jac = rng.normal(size=(4, 3, nv))
    bias = rng.normal(scale=10.0, size=nv)
    dofs = rng.permutation(np.arange(6, nv)).astype(np.int64)
    stance_arr = np.array(stance, dtype=bool)
    got = gravity_feedforward(bias, jac, stance_arr, mass, dofs)
    np.testing.assert_allclose(got, expected_feedforward(bias, jac, stance, mass, dofs), rtol=1e-12, atol=1e-12)
    assert got.shape == (12,)


@pytest.mark.parametrize("stance", STANCE_SETS)
def test_force_feedforward_is_the_jacobian_transpose_of_any_forces(stance):
    """force_feedforward_into (the balance QP's path): τ = b_j − Σ_i J_(i,j)ᵀ F_i for arbitrary
    forces (all three rows enter), and with F_i = m g / n_stance ẑ on the stance feet it is the
    gravity share's τ."""
    rng = np.random.default_rng(11)
    nv, mass = 18, 12.1
    jac, bias = rng.normal(size=(4, 3, nv)), rng.normal(scale=10.0, size=nv)
    dofs = rng.permutation(np.arange(6, nv)).astype(np.int64)
    forces = rng.normal(scale=30.0, size=(4, 3))
    got = np.empty(12)
    force_feedforward_into(bias, jac, forces, dofs, got)
    np.testing.assert_allclose(got, bias[dofs] - np.einsum("iaj,ia->j", jac[:, :, dofs], forces), rtol=1e-12, atol=1e-9)
    share = np.zeros((4, 3))
    share[np.array(stance), 2] = mass * GRAVITY / sum(stance)
    force_feedforward_into(bias, jac, share, dofs, got)
    np.testing.assert_allclose(got, gravity_feedforward(bias, jac, np.array(stance), mass, dofs), rtol=1e-12, atol=1e-9)


def test_no_stance_leg_gives_the_bias():
    """No support leg: τ = b_j exactly (and no division by n_stance = 0)."""
    rng = np.random.default_rng(3)
    jac = rng.normal(size=(4, 3, 18))
    bias = rng.normal(size=18)
    dofs = np.arange(6, 18, dtype=np.int64)
    got = gravity_feedforward(bias, jac, np.zeros(4, dtype=bool), 12.1, dofs)
    np.testing.assert_array_equal(got, bias[6:18])
    bias_before = bias.copy()
    gravity_feedforward(bias, jac, np.ones(4, dtype=bool), 12.1, dofs)
    np.testing.assert_array_equal(bias, bias_before)  # the input is not modified


# -- (c), (d) the real robot -----------------------------------------------------------------
@pytest.fixture(scope="module")
def standing():
    """The default quadruped at its standing pose, at rest, after begin_step (bias = G)."""
    rig = assemble(Config())
    plant = rig.plant
    qpos = rig.qpos0
    plant.set_state(qpos)
    plant.begin_step()
    state = plant.observe()
    return {
        "rig": rig,
        "qpos": qpos,
        "bias": state.bias.copy(),
        "jac": state.foot_jac_w.copy(),
        "points": plant.point_w.copy(),
        "mass": rig.robot.description.total_mass,
    }


def test_contact_jacobians_are_mujocos(standing):
    """The Jacobians handed to the feed-forward equal mj_jac at the contact points, and their
    trunk translation columns are the identity (free joint: world-frame translation dofs)."""
    plant = standing["rig"].plant
    for i in range(4):
        jacp = np.zeros((3, plant.model.nv))
        mujoco.mj_jac(plant.model, plant.data, jacp, None, standing["points"][i], plant.site_body[i])
        np.testing.assert_allclose(standing["jac"][i], jacp, atol=1e-12)
        np.testing.assert_allclose(standing["jac"][i][:, 0:3], np.eye(3), atol=1e-12)


@pytest.mark.parametrize("stance", STANCE_SETS)
def test_real_robot_support_forces_carry_the_weight(standing, stance):
    """Recover the vertical foot forces implied by τ_ff: b_j - τ_ff = J_zᵀ f with J_z (4, 12) the
    feet's z rows on the joint columns (disjoint legs, rank 4), f by least squares. Then

        f_i = m g / n_stance on stance feet, 0 on the others,   Σ f_i = m g = 118.701 N,

    and the trunk z-translation row of Σ_i J_iᵀ F_i (F_i = f_i ẑ) equals bias[2] = m g: at rest
    the free joint's z dof carries the whole weight (both within 1e-9 relative)."""
    rig, bias, jac, mass = standing["rig"], standing["bias"], standing["jac"], standing["mass"]
    dofs = rig.plant.dof_idx
    weight = mass * GRAVITY
    stance_arr = np.array(stance, dtype=bool)
    tau = gravity_feedforward(bias, jac, stance_arr, mass, dofs)
    jz = jac[:, 2, :][:, dofs]  # (4, 12)
    f, *_ = np.linalg.lstsq(jz.T, bias[dofs] - tau, rcond=None)
    np.testing.assert_allclose(f, np.where(stance_arr, weight / stance_arr.sum(), 0.0), rtol=1e-9, atol=1e-9 * weight)
    assert f.sum() == pytest.approx(weight, rel=1e-9)
    generalized = np.einsum("in,i->n", jac[:, 2, :], f)  # Σ J_iᵀ (f_i ẑ), (nv,)
    assert bias[2] == pytest.approx(weight, rel=1e-9)
    assert generalized[2] == pytest.approx(bias[2], rel=1e-9)


def test_open_loop_feedforward_is_quasi_static_except_the_com_offset_moment(standing):
    """Is τ_ff alone (no PID) a static equilibrium of the standing robot? Not exactly, and it
    should not be: the equal split F_i = m g/4 ẑ puts the centre of pressure at the feet's centroid
    c̄, while the whole-body COM of the default robot lies ~2.2 cm behind it (the legs' masses sit
    behind the hips). Run open loop through the plant, the trunk pitches by ~0.18 rad in 0.2 s.
    What is physically true at t = 0, with ctrl = τ_ff and qfrc_applied = Σ J_iᵀ F_i (ideal F),
    q̇ = 0 and no other constraint active, is the generalized-force balance MuJoCo computes:

        M q̈ = S τ_ff + Σ J_iᵀ F_i - G = r,   r_joints = 0,   r_(x, y, z) = 0,   r_yaw = 0,
        r_roll  = m g (ȳ_c - y_com),   r_pitch = m g (x_com - x̄_c)

    (moments about the trunk origin, rotational dofs = world axes at the level pose; measured
    r_pitch = -2.602 N·m). And the joints are quasi-static compared with the same support
    without motor torque (the legs fold under the weight): ‖q̈_joints‖ is < 3 % of that
    (measured ≈ 1.9 %; the rest is the pitch moment coupled through M⁻¹)."""
    rig, qpos, bias, jac, mass = (standing[k] for k in ("rig", "qpos", "bias", "jac", "mass"))
    plant, weight = rig.plant, mass * GRAVITY
    model = plant.model
    forces = np.zeros((4, 3))
    forces[:, 2] = weight / 4
    applied = np.einsum("ikn,ik->n", jac, forces)
    tau = gravity_feedforward(bias, jac, np.ones(4, dtype=bool), mass, plant.dof_idx)

    def forward(ctrl):
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        data.ctrl[plant.actuator_ids] = ctrl
        data.qfrc_applied[:] = applied
        mujoco.mj_forward(model, data)
        assert data.nefc == 0  # no joint limit or MuJoCo contact shares the load
        m_qacc = np.zeros(model.nv)
        mujoco.mj_mulM(model, data, m_qacc, data.qacc)
        return data, m_qacc

    data, residual = forward(tau)
    com = data.subtree_com[plant.model.body("trunk").id]
    centroid = standing["points"].mean(axis=0)
    trunk_origin = qpos[0:3]
    expected = np.zeros(model.nv)
    expected[3] = weight * (centroid[1] - com[1])  # roll, about the trunk origin's x axis
    expected[4] = weight * ((com[0] - trunk_origin[0]) - (centroid[0] - trunk_origin[0]))  # pitch
    np.testing.assert_allclose(residual, expected, atol=1e-9 * weight)
    assert abs(expected[4]) > 1.0  # the offset is real on the default robot (≈ 2.6 N·m)

    joints = plant.dof_idx
    qacc_ff = data.qacc[joints].copy()
    data0, _ = forward(np.zeros(len(joints)))
    qacc_none = data0.qacc[joints]
    assert np.linalg.norm(qacc_ff) < 0.03 * np.linalg.norm(qacc_none)
