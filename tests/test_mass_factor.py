"""The contact layer's metric M̃ = M + h·D (physics/contact/mass_factor.py) on MuJoCo's sparse M, against
dense numpy linear algebra on the biped (a free joint and two 6-dof legs: a branching tree) and the
default quadruped, at random postures with random joint damping:

    Lᵀ diag(d) L = M̃   (L unit lower triangular, nonzero only at (k, ancestor of k))
    L⁻ᵀ x  = solve(Lᵀ, x)
    W = J M̃⁻¹ Jᵀ  from the contact step's Yᵀ d⁻¹ Y equals the dense product
"""

import mujoco
import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.physics.contact.layer import ContactMemory, solve_contacts
from legsim.physics.contact.mass_factor import MassMetric, factor_damped, solve_lt
from legsim.sim.rig import assemble
from legsim.sim.loop import Loop

DT = 1e-3  # [s]


def biped_model() -> tuple[mujoco.MjModel, mujoco.MjData]:
    _, cfg = load_config("biped", [], None, 1.0)
    plant = assemble(cfg).plant
    return plant.model, plant.data


def quadruped_model() -> tuple[mujoco.MjModel, mujoco.MjData]:
    _, cfg = load_config("default", [], None, 1.0)
    plant = assemble(cfg).plant
    return plant.model, plant.data


def free_block_model() -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Two trees: a free box with a hinged pendulum, and a lone free box, whose 6 dofs MuJoCo's
    reduced layout stores as a diagonal (M_rownnz 1: the structural zeros are dropped)."""
    xml = """<mujoco><worldbody>
             <body><freejoint/><geom type="box" size=".1 .2 .05" pos=".05 0 0"/>
               <body><joint axis="0 1 0"/><geom size=".05" pos="0 0 -.2"/></body></body>
             <body pos="1 0 0"><freejoint/><geom type="box" size=".1 .2 .05"/></body>
             </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.nC < model.nM and np.all(model.M_rownnz[-6:] == 1)
    return model, mujoco.MjData(model)


def random_posture(model, data, rng) -> np.ndarray:
    """A random configuration and joint damping D (nv,) [N·m·s/rad]; M computed. Returns D."""
    data.qpos[7:] = rng.uniform(-0.6, 0.6, model.nq - 7)
    quat = rng.standard_normal(4)
    data.qpos[3:7] = quat / np.linalg.norm(quat)
    damping = np.zeros(model.nv)
    damping[6:] = rng.uniform(0.0, 400.0, model.nv - 6)  # a stuck joint's friction damping is ~1e4·F_s
    mujoco.mj_forward(model, data)
    return damping


def dense_factor(model, ld, diag_inv) -> tuple[np.ndarray, np.ndarray]:
    """(L (nv, nv) unit lower triangular, d (nv,)) from the sparse factor."""
    nv = model.nv
    lower = np.eye(nv)
    for k in range(nv):
        start, count = model.M_rowadr[k], model.M_rownnz[k]
        lower[k, model.M_colind[start:start + count - 1]] = ld[start:start + count - 1]
    return lower, 1.0 / diag_inv


def factor(model, data, damping) -> tuple[np.ndarray, np.ndarray, tuple]:
    layout = tuple(a.astype(np.int64) for a in (model.M_rowadr, model.M_rownnz, model.M_colind))
    ld, diag_inv = np.zeros(model.nC), np.zeros(model.nv)
    factor_damped(MassMetric(data.M, *layout, damping, ld, diag_inv), DT)
    return ld, diag_inv, layout


@pytest.mark.parametrize("build", [biped_model, quadruped_model, free_block_model], ids=["biped", "quadruped", "block"])
def test_factor_reproduces_the_damped_mass_matrix(build):
    model, data = build()
    rng = np.random.default_rng(3)
    for _ in range(5):
        damping = random_posture(model, data, rng)
        dense = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, dense)
        damped = dense + DT * np.diag(damping)
        ld, diag_inv, layout = factor(model, data, damping)
        lower, d = dense_factor(model, ld, diag_inv)
        np.testing.assert_allclose(lower.T @ np.diag(d) @ lower, damped, rtol=1e-12, atol=1e-12 * np.abs(damped).max())
        x = rng.standard_normal(model.nv)
        y = x.copy()
        solve_lt(ld, *layout, y)
        np.testing.assert_allclose(y, np.linalg.solve(lower.T, x), rtol=1e-10, atol=1e-12)
        # the Delassus form the contact step uses: xᵀ M̃⁻¹ z = (L⁻ᵀx)ᵀ d⁻¹ (L⁻ᵀz)
        z = rng.standard_normal(model.nv)
        yz = z.copy()
        solve_lt(ld, *layout, yz)
        np.testing.assert_allclose(y @ (diag_inv * yz), x @ np.linalg.solve(damped, z), rtol=1e-10)


def test_contact_step_delassus_is_the_damped_one():
    """The biped standing on its 8 sole corners (0.3 s into biped_stand): the contact step's forces
    equal those of the same solve (physics/contact/layer.py's solve_contacts) fed the dense W = J M̃⁻¹ Jᵀ
    and v_free = v + h J M̃⁻¹ f, and they carry the weight m g (Σ F_n within 5 %)."""
    _, cfg = load_config("biped_stand", [], None, 1.0)
    loop = Loop(assemble(cfg), np.random.default_rng(0))
    for k in range(300):
        loop._step(k)
    rig, plant = loop.rig, loop.rig.plant
    plant.begin_step()
    plant.joint_buffers.torque_cmd[:] = loop.motor_cmd
    plant.motors.drive(plant.joint_buffers)
    model, data, n = plant.model, plant.data, len(plant.depth)
    assert np.all(plant.depth > 0.0)
    dense = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, dense)
    damped = dense + plant.dt * np.diag(model.dof_damping)
    jac, smooth = plant._rhs[:-1].copy(), plant._rhs[-1].copy()
    W = jac @ np.linalg.solve(damped, jac.T)
    v_now = (jac @ data.qvel).reshape(n, 3)
    v_free = v_now + plant.dt * (jac @ np.linalg.solve(damped, smooth)).reshape(n, 3)
    layer = plant.contact
    memory = ContactMemory(*(array.copy() for array in layer.memory))
    expected = np.zeros((n, 3))
    solve_contacts(plant.depth.copy(), v_now, v_free, W, memory, layer.params, plant.dt, expected)
    plant._solve_contact()
    np.testing.assert_allclose(plant.contact_force_l, expected, rtol=1e-9, atol=1e-9)
    assert expected[:, 2].sum() == pytest.approx(rig.robot.description.total_mass * 9.81, rel=0.05)
