"""Balance quantities: centre of pressure, support-polygon margin, capture point (closed forms)."""

import numpy as np

from legsim.core.constants import GRAVITY
from legsim.task.balance import capture_point, center_of_pressure, support_margin

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])  # an interior point too


def test_center_of_pressure_is_the_force_weighted_mean():
    """p = Σ F_z,i r_i / Σ F_z,i; pulling (negative) normal forces count as zero; no load -> NaN."""
    points = np.array([[0.08, 0.045, 0.0], [0.08, -0.045, 0.0], [-0.08, 0.045, 0.0], [-0.08, -0.045, 0.0]])
    forces = np.array([[0.0, 0.0, 30.0], [1.0, 0.0, 10.0], [0.0, 0.0, 0.0], [0.0, 0.0, -5.0]])
    cop, total = center_of_pressure(points, forces)
    assert total == 40.0
    np.testing.assert_allclose(cop, (30.0 * points[0, :2] + 10.0 * points[1, :2]) / 40.0)
    cop, total = center_of_pressure(points, np.zeros((4, 3)))
    assert total == 0.0 and np.all(np.isnan(cop))


def test_support_margin_distances():
    """Unit square: inside, the distance to the nearest edge; outside, minus the distance to the
    nearest boundary point (an edge or a corner); fewer than 3 points or a line: -inf."""
    assert np.isclose(support_margin(SQUARE, 0.5, 0.4), 0.4)
    assert np.isclose(support_margin(SQUARE, 0.9, 0.5), 0.1)
    assert np.isclose(support_margin(SQUARE, 2.0, 0.5), -1.0)
    assert np.isclose(support_margin(SQUARE, 2.0, 2.0), -np.sqrt(2.0))
    # supports without area have no inside: minus the distance to the segment (a trot's diagonal)
    assert support_margin(SQUARE[:2], 0.5, 0.0) == 0.0
    assert np.isclose(support_margin(SQUARE[:2], 0.5, 0.3), -0.3)
    assert np.isclose(support_margin(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), 3.0, 0.0), -1.0)
    assert np.isclose(support_margin(SQUARE[:1], 3.0, 4.0), -5.0)
    assert support_margin(SQUARE[:0], 0.5, 0.5) == -np.inf
    assert support_margin(SQUARE, np.nan, 0.5) == -np.inf


def test_capture_point():
    """ξ = x + ẋ/ω, ω = √(g/z_c)."""
    xi = capture_point(np.array([0.01, -0.02]), np.array([0.2, 0.1]), 0.23)
    np.testing.assert_allclose(xi, [0.01 + 0.2 / np.sqrt(GRAVITY / 0.23), -0.02 + 0.1 / np.sqrt(GRAVITY / 0.23)])
