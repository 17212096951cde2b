"""leg_jacobian (task/quadruped/kinematics.py) against central finite differences of leg_fk.

    J[i, r, c] = ∂p_r/∂q_c of leg i's foot centre p (relative to its abad origin, trunk frame)
              ≈ (fk(q + h·e_c) − fk(q − h·e_c))_r / (2h),   error O(h²·|p'''|) + O(ε·|p|/h)

With h = 1e-6 rad and |p| < 0.5 m both terms are below 1e-9 m/rad.
"""

import numpy as np
import pytest

from legsim.core.leg_geometry import LegGeometry
from legsim.task.quadruped.kinematics import leg_fk, leg_jacobian

STEP_RAD = 1e-6


@pytest.fixture(scope="module")
def geo():
    """Two left and two right legs with unequal thigh and shank."""
    return LegGeometry(
        hip_pos_b=np.array([[0.2, 0.05, 0.0], [0.2, -0.05, 0.0], [-0.2, 0.05, 0.0], [-0.2, -0.05, 0.0]]),
        side=np.array([1.0, -1.0, 1.0, -1.0]),
        abad_offset=0.07,
        thigh_length=0.21,
        shank_length=0.19,
        foot_radius=0.02,
        q_lower=np.tile([-0.8, -1.6, -2.7], (4, 1)),
        q_upper=np.tile([0.8, 2.6, -0.5], (4, 1)),
    )


def central_difference(q, geo):
    jac = np.empty((4, 3, 3))
    for c in range(3):
        dq = np.zeros((4, 3))
        dq[:, c] = STEP_RAD
        jac[:, :, c] = (leg_fk(q + dq, geo) - leg_fk(q - dq, geo)) / (2 * STEP_RAD)
    return jac


def test_jacobian_matches_central_differences_of_fk(geo):
    rng = np.random.default_rng(11)
    for _ in range(200):
        q = rng.uniform(geo.q_lower, geo.q_upper)
        np.testing.assert_allclose(leg_jacobian(q, geo), central_difference(q, geo), rtol=0, atol=1e-7)


def test_jacobian_at_zero_angles_by_hand(geo):
    """At q = 0 the leg hangs straight down: p = (0, y0, −(l1 + l2)). Turning the abad moves the
    foot by (0, l1 + l2, y0) per rad, the hip by (−(l1 + l2), 0, 0), the knee by (−l2, 0, 0)."""
    l12, l2 = geo.thigh_length + geo.shank_length, geo.shank_length
    jac = leg_jacobian(np.zeros((4, 3)), geo)
    for i, side in enumerate(geo.side):
        expected = np.array([[0.0, -l12, -l2], [l12, 0.0, 0.0], [side * geo.abad_offset, 0.0, 0.0]])
        np.testing.assert_allclose(jac[i], expected, atol=1e-15)
