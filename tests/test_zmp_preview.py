"""ZMP preview control (Kajita 2003) on a step-wise ZMP reference."""

import numpy as np
from scipy.linalg import solve_discrete_are

from legsim.task.biped.footsteps import plan_footsteps, zmp_reference
from legsim.task.biped.zmp_preview import preview_gains, preview_step, zmp_of

DT, Z_C = 0.01, 0.26


def _stepwise_reference(t):
    """(len(t), 2): 0 until 1 s, then steps every 0.5 s: x advances 0.1 m, y alternates ±0.05 m."""
    k = np.floor((t - 1.0) / 0.5)
    y = np.where(t < 1.0, 0.0, np.where(k % 2 == 0, 0.05, -0.05))
    x = np.where(t < 1.0, 0.0, 0.1 * (k + 1))
    return np.stack([x, y], axis=1)


def _track(gains, reference, t):
    state, zmp = np.zeros((2, 3)), []
    for tk in t:
        state = preview_step(gains, state, reference(tk + DT * np.arange(1, gains.horizon + 1)))
        zmp.append(zmp_of(gains, state))
    return np.array(zmp), state


def test_gains_solve_the_riccati_equation():
    """K = (R + BᵀPB)⁻¹ BᵀPA with P from the DARE; f_1 = (R + BᵀPB)⁻¹ Bᵀ CᵀQ; horizon 1.6 s."""
    g = preview_gains(DT, Z_C, preview_s=1.6, q=1.0, r=1e-8)
    assert g.horizon == 160
    p = solve_discrete_are(g.A, g.B[:, None], np.outer(g.C, g.C), np.array([[1e-8]]))
    s = 1e-8 + g.B @ p @ g.B
    np.testing.assert_allclose(g.K, (g.B @ p @ g.A) / s, rtol=1e-9)
    assert np.isclose(g.f[0], g.B @ g.C / s, rtol=1e-9)
    assert np.max(np.abs(np.linalg.eigvals(g.A - np.outer(g.B, g.K)))) < 1.0  # closed loop stable
    assert np.isclose(g.f.sum(), g.K @ np.array([1.0, 0.0, 0.0]), rtol=1e-3)  # unit DC gain: Σf = K·[1,0,0]


def test_preview_tracks_stepwise_zmp_within_5mm():
    """Cart-table ZMP p = x − (zc/g) ẍ tracks a step-wise reference: RMS error < 5 mm after the first step."""
    t = np.arange(0.0, 8.0, DT)
    zmp, _ = _track(preview_gains(DT, Z_C), _stepwise_reference, t)
    err = zmp - _stepwise_reference(t + DT)
    after_first = t + DT >= 1.5
    rms = np.sqrt(np.mean(np.sum(err[after_first] ** 2, axis=1)))
    assert rms < 0.005


def test_footstep_walk_com_ends_over_the_feet():
    """A 0.15 m/s footstep plan: the COM ends at rest midway between the final feet."""
    plan = plan_footsteps(0.15, 0.5, 0.2, 0.1, 1.0, 6.0)
    assert plan.n_steps == 10
    final_mid = plan.feet_xy[-1].mean(axis=0)
    assert np.isclose(final_mid[0], 0.15 * 0.5 * 9.5, atol=1e-12)  # feet advance 2L per step, the first L
    t = np.arange(0.0, 9.0, DT)
    _, state = _track(preview_gains(DT, Z_C), lambda s: zmp_reference(plan, s), t)
    np.testing.assert_allclose(state[:, 0], final_mid, atol=1e-4)
    np.testing.assert_allclose(state[:, 1:], 0.0, atol=1e-3)
