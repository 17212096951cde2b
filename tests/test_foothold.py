"""Foothold adjustment off terrain edges (task/quadruped/foothold.py) on closed-form grounds.

Probes p_j = p_raw + j·a·x̂_H with a = (r + margin)/2; a candidate k·a is flat when no probe
interval within ±2a of it rises more than EDGE_SLOPE·a. So on a step edge at x_e the chosen
foothold keeps every probe interval within ±d = ±2a of it off the edge: |x_td − x_e| ≥ d − a.
"""

import numpy as np
import pytest

from legsim.task.quadruped.foothold import EDGE_MARGIN_M, EDGE_SLOPE, FootholdSelector

RADIUS = 0.02


def _choose(ground, raw_x, yaw=0.0):
    sel = FootholdSelector(RADIUS)
    heading = np.array([np.cos(yaw), np.sin(yaw)])
    raw = np.outer(raw_x, heading)  # (4, 2) world xy on a line through the origin along the heading
    pts = sel.probe_points(raw, yaw)
    along = pts @ heading
    shift, h = sel.choose(ground(along))
    return sel, shift, h


def test_flat_ground_and_a_slope_keep_the_raibert_point():
    raw = np.array([0.1, 0.3, -0.2, 0.0])
    for ground in (lambda x: np.zeros_like(x), lambda x: np.tan(np.deg2rad(30.0)) * x):
        _, shift, h = _choose(ground, raw)
        np.testing.assert_array_equal(shift, 0.0)
        np.testing.assert_allclose(h, ground(raw), atol=1e-15)


@pytest.mark.parametrize("yaw", [0.0, 0.4])
def test_a_foothold_near_a_riser_moves_to_the_nearest_flat_candidate(yaw):
    """Riser of 5 cm at x_e = 0.8, a = 0.025 m. Raw 0.79: +a (0.815), -a (0.765) and +2a (0.84)
    each have the edge within their ±2a window; -2a (0.74, window 0.69..0.79) is the first flat
    one. Raw 0.81: +a, -a fail, +2a (0.86, window 0.81..0.91) is flat. Far points stay."""
    edge, rise = 0.8, 0.05
    stairs = lambda x: np.where(x >= edge, rise, 0.0)  # noqa: E731
    raw = np.array([edge - 0.01, edge + 0.01, edge - 0.2, edge + 0.2])
    sel, shift, h = _choose(stairs, raw, yaw)
    a = sel.spacing_m
    assert a == pytest.approx((RADIUS + EDGE_MARGIN_M) / 2) == pytest.approx(0.025)
    np.testing.assert_allclose(shift, [-2 * a, 2 * a, 0.0, 0.0], atol=1e-12)
    chosen = raw + shift
    assert np.all(np.abs(chosen[:2] - edge) >= 2 * a)  # foot sphere + margin clear of the edge
    np.testing.assert_allclose(h, stairs(chosen), atol=1e-15)


def test_no_flat_candidate_keeps_the_raw_point():
    """Ridges every a (steeper than EDGE_SLOPE between every pair of probes): nothing is flat."""
    sel = FootholdSelector(RADIUS)
    bumpy = lambda x: 2 * EDGE_SLOPE * sel.spacing_m * (np.round(x / sel.spacing_m) % 2)  # noqa: E731
    raw = np.full(4, 0.5)
    _, shift, h = _choose(bumpy, raw)
    np.testing.assert_array_equal(shift, 0.0)
    np.testing.assert_allclose(h, bumpy(raw), atol=1e-15)
