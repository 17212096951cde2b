"""Leg FK/IK (acceptance 5) and their agreement with the MuJoCo model the physics layer builds."""

import dataclasses

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from legsim.core.config.robot import RobotConfig
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.model.build import build_quadruped_spec
from legsim.physics.terrain.surfaces import PlaneTerrain
from legsim.robots.quadruped import describe_quadruped
from legsim.task.quadruped.kinematics import leg_fk, leg_ik, reach_limits


@pytest.fixture(scope="module")
def geo():
    return describe_quadruped(RobotConfig()).legs


def in_workspace(p, geo):
    """Independent workspace test: the leg length in the abad plane L = sqrt(py² + pz² - y0²) must
    exist and the hip-pitch-to-foot distance D = sqrt(px² + L²) must lie within the knee-limited
    reach [sqrt(l1² + l2² + 2 l1 l2 cos|θk,max|), sqrt(l1² + l2² + 2 l1 l2 cos|θk,min|)]."""
    l1, l2 = geo.thigh_length, geo.shank_length
    y0 = geo.side * geo.abad_offset
    leg_sq = p[:, 1] ** 2 + p[:, 2] ** 2 - y0**2
    bent, straight = np.abs(geo.q_lower[:, 2]), np.abs(geo.q_upper[:, 2])
    d_min = np.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * np.cos(bent))
    d_max = np.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * np.cos(straight))
    dist = np.sqrt(p[:, 0] ** 2 + np.maximum(leg_sq, 0.0))
    margin = 1e-6
    return (leg_sq > margin) & (dist > d_min + margin) & (dist < d_max - margin)


def test_fk_of_ik_is_identity_over_a_workspace_grid(geo):
    """FK(IK(p)) = p within 1e-9 m for every grid point inside the workspace (every leg)."""
    axis = np.linspace(-0.4, 0.4, 21)
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    checked = 0
    for point in grid:
        p = np.tile(point, (4, 1))
        inside = in_workspace(p, geo)
        q, reachable = leg_ik(p, geo)
        assert reachable[inside].all()
        assert np.abs(leg_fk(q, geo)[inside] - p[inside]).max(initial=0.0) < 1e-9
        checked += inside.sum()
    assert checked > 8000  # the grid really covers the workspace of the four legs


def test_ik_of_fk_recovers_joint_angles(geo):
    rng = np.random.default_rng(3)
    lower, upper = geo.q_lower.copy(), geo.q_upper.copy()
    lower[:, 2], upper[:, 2] = lower[:, 2] + 0.05, upper[:, 2] - 0.05  # stay off the reach shell
    lower[:, 0], upper[:, 0] = -0.6, 0.6
    for _ in range(300):
        q = rng.uniform(lower, upper)
        # the IK's branch: foot below the hip pitch axis in the leg plane (walking postures)
        sagittal_z = -geo.thigh_length * np.cos(q[:, 1]) - geo.shank_length * np.cos(q[:, 1] + q[:, 2])
        q[sagittal_z > -0.02] = [0.0, 0.8, -1.6]
        q_back, reachable = leg_ik(leg_fk(q, geo), geo)
        assert reachable.all()
        np.testing.assert_allclose(q_back, q, atol=1e-9)


def test_outside_the_workspace_ik_clamps_to_the_boundary_without_nan(geo):
    """A target beyond the maximum reach D_max comes back on the shell D = D_max, in the same
    direction: in the abad plane (x, -L) is scaled by D_max / D."""
    _, d_max = reach_limits(geo)
    targets = np.array([[0.3, 0.0, -0.6], [-0.5, 0.1, -0.3], [0.0, 0.2, -1.0], [0.6, -0.3, 0.2]])
    q, reachable = leg_ik(targets, geo)
    assert np.isfinite(q).all() and not reachable.any()
    y0 = geo.side * geo.abad_offset
    for i, p in enumerate(targets):
        leg_len = np.sqrt(p[1] ** 2 + p[2] ** 2 - y0[i] ** 2)
        dist = np.hypot(p[0], leg_len)
        scale = d_max[i] / dist
        abad = np.arctan2(p[2], p[1]) - np.arctan2(-leg_len, y0[i])
        expected = Rotation.from_euler("x", abad).as_matrix() @ np.array([p[0] * scale, y0[i], -leg_len * scale])
        np.testing.assert_allclose(leg_fk(q, geo)[i], expected, atol=1e-7)


def test_ik_never_returns_nan_even_at_the_hip(geo):
    q, reachable = leg_ik(np.zeros((4, 3)), geo)
    assert np.isfinite(q).all() and not reachable.any()


def test_fk_matches_the_mujoco_model(geo):
    """The task layer's FK and the physics builder describe the same robot: with the trunk welded
    at z = 0.5 m, MuJoCo's foot sites sit at hip_pos_b + FK(q) + (0, 0, 0.5)."""
    desc = describe_quadruped(RobotConfig())
    model = build_quadruped_spec(desc, 0.001, PlaneTerrain(0.0), fixed_base=True).compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(geo.q_lower, geo.q_upper)
        for name, value in zip(JOINT_NAMES, q.reshape(-1)):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
        mujoco.mj_kinematics(model, data)
        sites = np.array([data.site(f"{leg}_foot").xpos for leg in LEGS])
        expected = geo.hip_pos_b + leg_fk(q, geo) + np.array([0.0, 0.0, 0.5])
        np.testing.assert_allclose(sites, expected, atol=1e-12)


@pytest.mark.parametrize("knee_lower, knee_upper, bent, straight", [
    (-np.inf, np.inf, np.pi, 0.0),  # a continuous knee (mini cheetah, laikago): folded to straight
    (-2.7, 0.3, 2.7, 0.0),  # a range through 0 reaches straight
    (-4.0, -0.5, np.pi, 0.5),  # a knee cannot fold further than π
])
def test_workspace_of_unlimited_or_wide_knees_is_finite(geo, knee_lower, knee_upper, bent, straight):
    """reach_limits = sqrt(l1² + l2² + 2 l1 l2 cos θk) at the most bent and straightest knee
    the range allows, with numpy's warnings raised as errors (cos(inf) used to give NaN bounds
    and NaN joint targets on continuous knees); the IK of targets everywhere stays finite."""
    lower, upper = geo.q_lower.copy(), geo.q_upper.copy()
    lower[:, 2], upper[:, 2] = knee_lower, knee_upper
    wide = dataclasses.replace(geo, q_lower=lower, q_upper=upper)
    l1, l2 = geo.thigh_length, geo.shank_length
    with np.errstate(all="raise"):
        d_min, d_max = reach_limits(wide)
        targets = np.random.default_rng(0).uniform(-0.5, 0.5, (400, 3))
        q, _ = leg_ik(targets, wide)
    np.testing.assert_allclose(d_min, np.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * np.cos(bent)), atol=1e-12)
    np.testing.assert_allclose(d_max, np.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * np.cos(straight)), atol=1e-12)
    assert np.all(np.isfinite(q))
