"""Acceptance 1 (issue 2): the compiled quadruped has the inertia its description says.

Body fixed to the world, gravity off, the robot at rest at a non-trivial pose, 10 N·m on one hip
joint and zero elsewhere, one mj_forward: at rest with no gravity the bias C q̇ + G is zero, so

    M(q) q̈ = τ e_hip.

*Knee (and abad) locked* (a model variant in which the other joints of that leg are removed and the
shank is welded at the knee angle), the hip is a single rotating body and

    q̈_hip = τ / I_eff,
    I_eff = I_rotor·N²                                   (armature, reflected rotor inertia)
          + I_thigh,yy + m_thigh·(l_t/2)²                (thigh about the hip axis, parallel axes)
          + I_shank,yy + m_shank·d²,                     (shank about the hip axis, parallel axes)
    d²    = l_t² + (l_s/2)² + 2·l_t·(l_s/2)·cos(q_knee)  (hip axis to shank COM, law of cosines)

(I_yy are the cylinders' moments about their own centres, perpendicular to their axis.)

*Knee and abad free*, the hip does not see I_eff: q̈_leg = M_leg⁻¹ τ e_hip, so
q̈_hip = τ·(M_leg⁻¹)_hh = τ / (M_hh − M_ho M_oo⁻¹ M_oh) > τ / I_eff, with M_hh = I_eff.
That test builds the leg's 3×3 mass matrix from the description with the composite formula

    M = I_rotor·N²·1 + Σ_b ( m_b J_v,bᵀ J_v,b + J_ω,bᵀ R_b I_b R_bᵀ J_ω,b ),
    J_v,b[:, j] = a_j × (c_b − p_j),  J_ω,b[:, j] = a_j   (joint j at p_j with axis a_j, on b's chain)

and compares MuJoCo's q̈ for the three joints with M⁻¹ τ.
"""

import mujoco
import numpy as np
import pytest

from legsim.core.config.robot import RobotConfig
from legsim.physics.model.build import build_quadruped_spec
from legsim.physics.terrain.surfaces import PlaneTerrain
from legsim.robots.inertia import box_inertia, cylinder_inertia
from legsim.robots.quadruped import describe_quadruped

TAU = 10.0  # [N·m] on the hip
Q_HIP = 0.4  # [rad]
Q_KNEE = -1.2  # [rad], knee bent
Q_ABAD = 0.3  # [rad], for the coupled test
DT = 1e-3  # [s]
REL_TOL = 0.02  # the 2 %


@pytest.fixture(scope="module")
def desc():
    return describe_quadruped(RobotConfig())


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def hip_inertia_knee_locked(desc, q_knee: float) -> float:
    """I_eff about the hip axis with the knee locked at q_knee [kg·m²] (formula in the module doc)."""
    lt, ls = desc.legs.thigh_length, desc.legs.shank_length
    d_sq = lt**2 + (ls / 2) ** 2 + 2 * lt * (ls / 2) * np.cos(q_knee)
    thigh = desc.thigh.inertia[1] + desc.thigh.mass * (lt / 2) ** 2
    shank = desc.shank.inertia[1] + desc.shank.mass * d_sq
    return desc.armature + thigh + shank


def leg_mass_matrix(desc, leg_index: int, q: np.ndarray) -> np.ndarray:
    """(3, 3) mass matrix of one leg (abad, hip, knee) with the trunk fixed, from the description."""
    geo = desc.legs
    side = geo.side[leg_index]
    mirror = np.array([1.0, side, 1.0])  # right legs: abad COM mirrored in y
    r_abad = _rot_x(q[0])
    p_abad = geo.hip_pos_b[leg_index]
    r_thigh = r_abad @ _rot_y(q[1])
    p_thigh = p_abad + r_abad @ np.array([0.0, side * geo.abad_offset, 0.0])
    r_shank = r_thigh @ _rot_y(q[2])
    p_shank = p_thigh + r_thigh @ np.array([0.0, 0.0, -geo.thigh_length])
    axes = [np.array([1.0, 0.0, 0.0]), r_abad[:, 1], r_thigh[:, 1]]
    points = [p_abad, p_thigh, p_shank]
    bodies = [
        (desc.abad_link, desc.abad_link.com * mirror, p_abad, r_abad),
        (desc.thigh, desc.thigh.com, p_thigh, r_thigh),
        (desc.shank, desc.shank.com, p_shank, r_shank),
    ]
    M = desc.armature * np.eye(3)
    for b, (link, com_local, origin, rot) in enumerate(bodies):
        com = origin + rot @ com_local
        jv, jw = np.zeros((3, 3)), np.zeros((3, 3))
        for j in range(b + 1):  # joints 0..b move body b
            jv[:, j] = np.cross(axes[j], com - points[j])
            jw[:, j] = axes[j]
        inertia_w = rot @ np.diag(link.inertia) @ rot.T
        M += link.mass * jv.T @ jv + jw.T @ inertia_w @ jw
    return M


def _fixed_quadruped(desc, locked_leg: str | None = None, q_knee: float = 0.0):
    spec = build_quadruped_spec(desc, DT, PlaneTerrain(), fixed_base=True)
    if locked_leg is not None:
        for name in (f"{locked_leg}_abad", f"{locked_leg}_knee"):
            spec.delete(spec.actuator(name))
            spec.delete(spec.joint(name))
        # weld the shank at the knee angle: rotation q_knee about the knee (y) axis
        spec.body(f"{locked_leg}_shank").quat = [np.cos(q_knee / 2), 0.0, np.sin(q_knee / 2), 0.0]
    model = spec.compile()
    model.opt.gravity[:] = 0.0
    return model, mujoco.MjData(model)


def _set_pose(model, data, q_abad: float = 0.0) -> None:
    """Every leg at (q_abad, Q_HIP, Q_KNEE), inside the joint ranges (no limit is active)."""
    pose = {"abad": q_abad, "hip": Q_HIP, "knee": Q_KNEE}
    for j in range(model.njnt):
        data.qpos[model.jnt_qposadr[j]] = pose[model.joint(j).name.split("_")[1]]


def _dof(model, name):
    return model.jnt_dofadr[model.joint(name).id]


@pytest.mark.parametrize("leg", ["FL", "RR"])
def test_hip_acceleration_knee_locked_is_tau_over_I_eff(desc, leg):
    """q̈_hip = τ / I_eff (knee and abad locked), within 2 %."""
    model, data = _fixed_quadruped(desc, locked_leg=leg, q_knee=Q_KNEE)
    _set_pose(model, data)
    data.ctrl[:] = 0.0
    data.ctrl[model.actuator(f"{leg}_hip").id] = TAU
    mujoco.mj_forward(model, data)
    assert data.nefc == 0  # no contact or joint limit active: the hip torque is the only force
    i_eff = hip_inertia_knee_locked(desc, Q_KNEE)
    expected = TAU / i_eff  # ≈ 409 rad/s² for the default robot
    measured = data.qacc[_dof(model, f"{leg}_hip")]
    assert measured == pytest.approx(expected, rel=REL_TOL)
    # every other joint stays at rest: legs are decoupled when the trunk is fixed
    others = np.delete(data.qacc, _dof(model, f"{leg}_hip"))
    assert np.abs(others).max() < 1e-9 * abs(expected)


def test_hip_mass_matrix_entry_is_I_eff(desc):
    """On the full model the hip's diagonal entry M_hh is I_eff at the current knee angle."""
    model, data = _fixed_quadruped(desc)
    _set_pose(model, data, q_abad=Q_ABAD)  # I_eff about the hip axis does not depend on abad
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    hip = _dof(model, "FL_hip")
    assert M[hip, hip] == pytest.approx(hip_inertia_knee_locked(desc, Q_KNEE), rel=REL_TOL)


def test_coupled_leg_acceleration_matches_description_mass_matrix(desc):
    """Knee and abad free: q̈_leg = M_leg⁻¹ (0, τ, 0) with M_leg from the description, within 2 %.

    The hip alone then accelerates at τ·(M⁻¹)_hh, clearly faster than τ / I_eff: that is why the
    τ / I_eff test locks the knee.
    """
    model, data = _fixed_quadruped(desc)
    q_leg = np.array([Q_ABAD, Q_HIP, Q_KNEE])
    names = ["FL_abad", "FL_hip", "FL_knee"]
    _set_pose(model, data, q_abad=Q_ABAD)
    data.ctrl[:] = 0.0
    data.ctrl[model.actuator("FL_hip").id] = TAU
    mujoco.mj_forward(model, data)
    assert data.nefc == 0
    M_leg = leg_mass_matrix(desc, 0, q_leg)
    expected = np.linalg.solve(M_leg, np.array([0.0, TAU, 0.0]))
    measured = data.qacc[[_dof(model, n) for n in names]]
    np.testing.assert_allclose(measured, expected, rtol=REL_TOL)  # ≈ (-39, 438, -202) rad/s²
    # the free-knee hip acceleration is not τ / I_eff (≈ 7 % faster here, more than the tolerance)
    locked = TAU / hip_inertia_knee_locked(desc, Q_KNEE)
    assert measured[1] / locked - 1.0 > 2 * REL_TOL


def test_total_mass_matches_description(desc):
    """Σ body masses of the compiled model = trunk + 4·(abad + thigh + shank) = desc.total_mass."""
    model, _ = _fixed_quadruped(desc)
    cfg = RobotConfig()
    by_hand = cfg.body_mass + 4 * (cfg.abad_link_mass + cfg.thigh_mass + cfg.shank_mass)  # 12.1 kg
    assert desc.total_mass == pytest.approx(by_hand, rel=1e-12)
    assert model.body_mass.sum() == pytest.approx(desc.total_mass, rel=1e-9)
    assert mujoco.mj_getTotalmass(model) == pytest.approx(desc.total_mass, rel=1e-9)


def test_box_inertia_hand_worked():
    """Box m = 6 kg, edges (0.4, 0.2, 0.1) m: I = m/12 (b²+c², a²+c², a²+b²)
    = 0.5·(0.04+0.01, 0.16+0.01, 0.16+0.04) = (0.025, 0.085, 0.100) kg·m²."""
    np.testing.assert_allclose(box_inertia(6.0, np.array([0.4, 0.2, 0.1])), [0.025, 0.085, 0.100], rtol=1e-12)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_cylinder_inertia_hand_worked(axis):
    """Cylinder m = 2 kg, r = 0.1 m, l = 0.6 m: I_axis = m r²/2 = 0.01 kg·m²,
    I_perp = m (3 r² + l²)/12 = 2·(0.03 + 0.36)/12 = 0.065 kg·m²."""
    expected = np.full(3, 0.065)
    expected[axis] = 0.01
    np.testing.assert_allclose(cylinder_inertia(2.0, 0.1, 0.6, axis=axis), expected, rtol=1e-12)
