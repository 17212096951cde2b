"""The contact Jacobian kernel against MuJoCo's own mj_jac."""

import mujoco
import numpy as np

from legsim.core.config import Config
from legsim.physics.model.build import new_spec
from legsim.physics.contact.jacobian import BodyTree, point_jacobians
from legsim.physics.terrain.surfaces import PlaneTerrain
from legsim.sim.rig import assemble


def kernel_jacobians(model, data, points, bodies):
    out = np.zeros((len(points), 3, model.nv))
    tree = BodyTree(
        data.subtree_com, model.body_rootid.astype(np.int64), model.body_parentid.astype(np.int64),
        model.body_dofadr.astype(np.int64), model.body_dofnum.astype(np.int64), model.dof_parentid.astype(np.int64),
        data.cdof,
    )
    point_jacobians(np.asarray(points, float), np.asarray(bodies, np.int64), tree, out)
    return out


def mujoco_jacobian(model, data, point, body):
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, np.asarray(point, float), int(body))
    return jacp


def test_foot_jacobians_match_mj_jac_at_random_states():
    """J[:, d] = cdof_lin[d] + cdof_ang[d] × (p - subtree_com[root]) along the chain, as mj_jac."""
    rig = assemble(Config())
    model, data = rig.plant.model, rig.plant.data
    rng = np.random.default_rng(5)
    for _ in range(10):
        data.qpos[:] = rig.plant.model.qpos0
        data.qpos[7:] = rng.uniform(-1.0, 1.0, 12)
        data.qpos[:3] = rng.normal(size=3)
        mujoco.mj_forward(model, data)
        points = rng.normal(scale=0.3, size=(4, 3))
        bodies = rig.plant.site_body
        ours = kernel_jacobians(model, data, points, bodies)
        for i in range(4):
            np.testing.assert_allclose(ours[i], mujoco_jacobian(model, data, points[i], bodies[i]), atol=1e-12)


def test_point_on_a_welded_body_moves_with_its_parent_joints():
    """A foot welded to a hinged link (no joint of its own, as URDF feet often are)."""
    spec = new_spec(0.001, PlaneTerrain(0.0))
    link = spec.worldbody.add_body(name="link", pos=[0.0, 0.0, 1.0])
    link.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0])
    link.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], mass=1.0)
    foot = link.add_body(name="foot", pos=[0.1, 0.0, -0.5])
    foot.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], mass=0.1)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[0] = 0.3
    mujoco.mj_forward(model, data)
    foot_id = model.body("foot").id
    point = data.xpos[foot_id] + [0.0, 0.0, -0.02]
    expected = mujoco_jacobian(model, data, point, foot_id)
    assert np.abs(expected).max() > 0.1  # the hinge really moves the foot
    np.testing.assert_allclose(kernel_jacobians(model, data, [point], [foot_id])[0], expected, atol=1e-12)
