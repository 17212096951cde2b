"""The biped's swing-foot trajectory (task/biped/swing.py) against its closed form

    p(s) = p0 + (p1 − p0)·c(s) + ẑ·h·(1 − cos 2πs)/2,   c(s) = 10s³ − 15s⁴ + 6s⁵

at lift-off p(0) = p0, touch-down p(1) = p1, apex p(1/2) = (p0 + p1)/2 + h ẑ, and zero velocity at
both ends (c'(0) = c'(1) = 0, sin 0 = sin 2π = 0): the central difference of p at s = 0 and 1
(clipped) is O(ds²) while mid-swing it is the analytic speed."""

import numpy as np

from legsim.task.biped.swing import swing_position

P0, P1, HEIGHT = np.array([0.0, 0.05, 0.0]), np.array([0.08, 0.05, 0.01]), 0.02  # [m]


def position(s: float) -> np.ndarray:
    out = np.empty(3)
    swing_position(P0, P1, s, HEIGHT, out)
    return out


def test_end_points_and_apex():
    np.testing.assert_allclose(position(0.0), P0, atol=1e-15)
    np.testing.assert_allclose(position(1.0), P1, atol=1e-15)
    np.testing.assert_allclose(position(0.5), (P0 + P1) / 2 + [0.0, 0.0, HEIGHT], atol=1e-15)
    np.testing.assert_allclose(position(1.7), P1, atol=1e-15)  # held after touch-down


def test_zero_velocity_at_lift_off_and_touch_down():
    ds = 1e-4
    for s in (ds, 1.0 - ds):  # one-sided difference next to each end: |p'| = O(ds)
        speed = np.linalg.norm(position(s + ds) - position(s - ds)) / (2 * ds)
        assert speed < 1e-2
    mid = (position(0.5 + ds) - position(0.5 - ds)) / (2 * ds)
    np.testing.assert_allclose(mid, (P1 - P0) * 30 * 0.5**2 * 0.5**2, rtol=1e-6)  # c'(1/2) = 30/16, sin π = 0


def test_in_place_on_the_lift_off_point():
    p = P0.copy()
    swing_position(p, P1, 0.25, HEIGHT, p)
    np.testing.assert_allclose(p, P0 + (P1 - P0) * (0.25**3 * (10 - 15 * 0.25 + 6 * 0.25**2)) + [0, 0, HEIGHT / 2])
