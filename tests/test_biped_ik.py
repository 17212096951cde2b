"""Biped leg IK against FK over the reachable set, and the damped-least-squares fallback."""

import numpy as np

from legsim.core.biped_geometry import BipedLegGeometry
from legsim.task.biped.ik import leg_fk, leg_ik, rot_y

GEO = BipedLegGeometry(
    hip_pos_b=np.array([[0.0, 0.05, -0.085], [0.0, -0.05, -0.085]]), thigh_length=0.10, shank_length=0.1029,
    ankle_height=0.045, foot_length=0.16, foot_width=0.09,
    q_lower=np.tile([-1.0, -0.8, -1.7, -0.1, -1.2, -0.8], (2, 1)), q_upper=np.tile([1.0, 0.8, 0.6, 2.1, 0.9, 0.8], (2, 1)),
)


def test_fk_of_ik_reproduces_the_pose():
    """Reachable set = FK of random joint angles (knee bent > 0.05 rad): FK(IK(pose)) = pose within
    1e-6 m and 1e-6 (rotation matrix entries, i.e. rad for small angles), both legs."""
    rng = np.random.default_rng(7)
    lo, hi = np.array([-0.6, -0.5, -1.3, 0.05, -0.9, -0.5]), np.array([0.6, 0.5, 0.5, 2.0, 0.7, 0.5])
    for i in range(500):
        leg = i % 2
        p, r = leg_fk(rng.uniform(lo, hi), GEO, leg)
        q, exact = leg_ik(p, r, GEO, leg)
        p2, r2 = leg_fk(q, GEO, leg)
        assert exact
        assert np.max(np.abs(p2 - p)) < 1e-6
        assert np.max(np.abs(r2 - r)) < 1e-6


def test_straight_leg_geometry():
    """q = 0: the sole is A + B + ankle height straight below the hip."""
    p, r = leg_fk(np.zeros(6), GEO, 0)
    np.testing.assert_allclose(p, GEO.hip_pos_b[0] - [0.0, 0.0, 0.10 + 0.1029 + 0.045], atol=1e-15)
    np.testing.assert_allclose(r, np.eye(3), atol=1e-15)


def test_knee_bend_law_of_cosines():
    """Hip-ankle distance C² = A² + B² + 2AB cos q3 for a knee bend q3 alone."""
    q = np.array([0.0, 0.0, 0.0, 0.8, 0.0, 0.0])
    pos, rot = leg_fk(q, GEO, 1)
    ankle = pos + rot @ np.array([0.0, 0.0, GEO.ankle_height])
    c2 = np.sum((GEO.hip_pos_b[1] - ankle) ** 2)
    assert np.isclose(c2, 0.1**2 + 0.1029**2 + 2 * 0.1 * 0.1029 * np.cos(0.8))


def test_out_of_reach_falls_back_to_least_squares():
    """A sole 5 cm beyond full extension: not exact; DLS stretches the leg straight towards it
    (|knee| ≤ 0.1 rad) and leaves the 5 cm along the leg as the remaining error."""
    target = GEO.hip_pos_b[0] - [0.0, 0.0, 0.10 + 0.1029 + 0.045 + 0.05]
    q, exact = leg_ik(target, np.eye(3), GEO, 0)
    assert not exact
    p, _ = leg_fk(q, GEO, 0)
    assert abs(q[3]) <= 0.1 + 1e-12  # straight, within the knee's range [-0.1, 2.1]
    assert np.isclose(np.linalg.norm(p - target), 0.05, atol=2e-3)
    q2, exact2 = leg_ik(target + [0.0, 0.0, 0.08], rot_y(0.1), GEO, 0)  # back in reach: exact again
    assert exact2
