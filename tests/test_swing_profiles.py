"""The swing profiles of gait.swing_profile (task/quadruped/swing.py) against their closed forms:
every profile starts and ends on its points with the end velocity and clears the higher end by
the step height at mid-swing; the quintic also with zero acceleration at both ends; the 12-point
Bézier through its end control points with its apex at mid-swing; the spline through its table;
the ellipse's apex h above the chord's midpoint (slope-corrected), the path above the chord."""

import numpy as np
import pytest

from legsim.task.quadruped.swing import (
    BEZIER_X,
    BEZIER_Z,
    CYCLOID,
    ELLIPSE,
    PROFILES,
    QUINTIC,
    SPLINE,
    SPLINE_B,
    SPLINE_C,
    SPLINE_S,
    profile_point,
    profile_timing_lift,
)

P0, P1 = np.array([0.10, 0.13, -0.25]), np.array([0.20, 0.13, -0.25])
V_END, T, H = np.array([-0.5, 0.0, 0.0]), 0.2, 0.06
DS = 1e-5  # progress step of the finite differences


def path(profile, s, p0=P0, p1=P1):
    return profile_point(profile, p0, p1, float(s), H, V_END, T)


def velocity(profile, s, p0=P0, p1=P1):
    """ṗ = dp/ds / T, one-sided differences at the ends."""
    lo, hi = max(s - DS, 0.0), min(s + DS, 1.0)
    return (path(profile, hi, p0, p1) - path(profile, lo, p0, p1)) / ((hi - lo) * T)


@pytest.mark.parametrize("profile", range(len(PROFILES)), ids=PROFILES)
def test_every_profile_starts_and_ends_on_its_points_at_the_end_velocity(profile):
    """p(0) = p0, p(1) = p1; ṗ(0) = ṗ(1) = v_end within the differences' O(Δs) error."""
    np.testing.assert_allclose(path(profile, 0.0), P0, atol=1e-12)
    np.testing.assert_allclose(path(profile, 1.0), P1, atol=1e-12)
    for s in (0.0, 1.0):
        np.testing.assert_allclose(velocity(profile, s), V_END, atol=5e-3)


@pytest.mark.parametrize("profile", [CYCLOID, QUINTIC, SPLINE], ids=["cycloid", "quintic", "spline"])
def test_mid_swing_is_the_step_height_above_the_higher_end(profile):
    """Symmetric timing c(1/2) = 1/2 and lift b(1/2) = 1: p(1/2) = midpoint + h, stepping up or down."""
    for p0, p1 in ((P0, P1 + [0, 0, 0.03]), (P1 + [0, 0, 0.03], P0)):
        apex = path(profile, 0.5, p0, p1)
        np.testing.assert_allclose(apex[:2], (p0 + p1)[:2] / 2, atol=1e-12)
        assert apex[2] == pytest.approx(max(p0[2], p1[2]) + H, abs=1e-12)


def test_quintic_has_zero_acceleration_at_both_ends():
    """q(s) = 10s³ − 15s⁴ + 6s⁵ (and the lift made of two of them) has q''(0) = q''(1) = 0, so the
    ground-relative acceleration vanishes at lift-off and touch-down; the cycloid's does not:
    c''(0) = 2π·(p1 − p0)/T² ≈ 99 m/s² here."""
    def accel(profile, s):
        inner = min(max(s, 2 * DS), 1 - 2 * DS)  # central second difference next to the end
        return (path(profile, inner + DS) - 2 * path(profile, inner) + path(profile, inner - DS)) / (DS * T) ** 2

    for s in (0.0, 1.0):
        assert np.abs(accel(QUINTIC, s)).max() < 0.5  # O(2Δs·q''') of the zero
        assert np.abs(accel(CYCLOID, s)).max() > 10.0  # the test can tell


def test_bezier_runs_from_its_end_control_points_to_its_apex():
    """12 control points: B(0) = P_0, B(1) = P_11; P_0 = P_1 and P_10 = P_11 give zero end slopes;
    symmetric points (x_k + x_(11−k) = 1, z_k = z_(11−k)) put the apex at s = 1/2, normalised to 1."""
    assert len(BEZIER_X) == len(BEZIER_Z) == 12
    np.testing.assert_allclose(BEZIER_X + BEZIER_X[::-1], 1.0)
    np.testing.assert_allclose(BEZIER_Z, BEZIER_Z[::-1])
    assert profile_timing_lift(1, 0.0) == (0.0, 0.0) and profile_timing_lift(1, 1.0) == pytest.approx((1.0, 0.0))
    c, lift = profile_timing_lift(1, 0.5)
    assert c == pytest.approx(0.5, abs=1e-12) and lift == pytest.approx(1.0, abs=1e-12)
    lifts = [profile_timing_lift(1, s)[1] for s in np.linspace(0, 1, 201)]
    assert max(lifts) == pytest.approx(1.0, abs=1e-9)  # the apex is the highest point
    apex = path(1, 0.5)
    assert apex[2] == pytest.approx(P0[2] + H, abs=1e-12)


def test_spline_passes_through_its_table():
    """The clamped cubic splines interpolate the table (s_k, c_k) and (s_k, b_k)."""
    for s, c, b in zip(SPLINE_S, SPLINE_C, SPLINE_B):
        assert profile_timing_lift(SPLINE, s) == pytest.approx((c, b), abs=1e-12)


def test_ellipse_apex_is_the_step_height_above_the_slope():
    """Seed 000 §3.3.2: the ellipse's major axis along the chord (slope α = atan(Δz/Δx)): at
    s = 1/2 the foot is h above the chord's midpoint, and the path never dips below the chord
    (z − chord(x) = h·sin θ ≥ 0 for zero end velocity)."""
    p1 = P0 + np.array([0.10, 0.0, 0.04])  # up a 22° slope
    apex = profile_point(ELLIPSE, P0, p1, 0.5, H, np.zeros(3), T)
    np.testing.assert_allclose(apex, (P0 + p1) / 2 + [0, 0, H], atol=1e-12)
    for s in np.linspace(0, 1, 51):
        p = profile_point(ELLIPSE, P0, p1, s, H, np.zeros(3), T)
        chord_z = P0[2] + (p[0] - P0[0]) / (p1[0] - P0[0]) * (p1[2] - P0[2])
        assert p[2] >= chord_z - 1e-12
