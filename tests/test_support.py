"""Support polygon, COM margin and ZMP (task/support.py) against scipy's Qhull and closed forms."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from legsim.task.support import (
    STABLE_TOLERANCE_M,
    centre_of_pressure,
    convex_hull,
    is_stable,
    margin,
)

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_hull_matches_qhull_on_random_feet():
    """Four random feet: the same vertex set as scipy's ConvexHull, counter-clockwise (area > 0)."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        points = rng.uniform(-0.3, 0.3, size=(4, 2))
        ours = convex_hull(points)
        qhull = points[ConvexHull(points).vertices]
        assert {tuple(p) for p in ours} == {tuple(p) for p in qhull}
        x, y = ours[:, 0], ours[:, 1]
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(ConvexHull(points).volume)


def test_degenerate_supports():
    """One foot is a point, two feet a segment; collinear middle feet are dropped."""
    assert convex_hull(np.array([[0.1, 0.2]])).shape == (1, 2)
    assert convex_hull(np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5]])).tolist() == [[0.0, 0.0], [1.0, 1.0]]
    assert len(convex_hull(np.zeros((0, 2)))) == 0


@pytest.mark.parametrize(
    "point, expected",
    [
        ((0.5, 0.5), 0.5),  # centre of the unit square: half a side to every edge
        ((0.5, 0.1), 0.1),  # nearest edge y = 0
        ((2.0, 0.5), -1.0),  # outside: distance to the edge x = 1
        ((2.0, 2.0), -np.sqrt(2.0)),  # outside a corner: distance to (1, 1)
    ],
)
def test_margin_of_unit_square(point, expected):
    assert margin(np.array(point), convex_hull(SQUARE)) == pytest.approx(expected)


def test_margin_of_line_support():
    """A trot's two diagonal feet: distance to the segment, always ≤ 0 (no interior)."""
    line = convex_hull(np.array([[0.2, 0.1], [-0.2, -0.1]]))
    assert margin(np.array([0.0, 0.0]), line) == pytest.approx(0.0)
    offset = np.array([0.1, -0.2]) / np.hypot(0.1, 0.2) * 0.015  # 1.5 cm off the line, along its normal
    assert margin(offset, line) == pytest.approx(-0.015)
    assert is_stable(np.array([-0.015, -STABLE_TOLERANCE_M - 1e-6])).tolist() == [True, False]
    assert margin(np.zeros(2), np.zeros((0, 2))) == -np.inf


def test_centre_of_pressure_closed_form():
    """p = Σ F_z p / Σ F_z over the pushing feet; a pulling foot (F_z < 0) carries nothing."""
    feet = np.array([[0.2, 0.1], [0.2, -0.1], [-0.2, 0.1], [-0.2, -0.1]])
    force_z = np.array([30.0, 10.0, 0.0, -5.0])
    np.testing.assert_allclose(centre_of_pressure(feet, force_z), [0.2, (30 * 0.1 - 10 * 0.1) / 40])
    assert np.isnan(centre_of_pressure(feet, np.zeros(4))).all()
