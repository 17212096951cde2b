"""The damped numeric IK a leg switches to while its mass matrix is ill-conditioned (seed 003 §2.3,
task/quadruped/cond_monitor.py): Levenberg-Marquardt on the leg's chain (task/chain_ik.py, seed 000 §3.3.3),
warm-started from that leg's last solution, joint ranges enforced.

For an abad-hip-knee leg the chain at q = 0 is the closed form's (task/quadruped/kinematics.py): abad axis
+x at the hip, hip pitch axis +y at side·l_abad beside it, knee axis +y l1 below that, the foot
centre l2 further down. On a reachable target it returns the analytic IK's joints (the walking
branch is the one the warm start follows); where the target leaves the workspace the analytic IK
moves it radially onto the reach shell, the damped solver to the nearest foot position its joint
ranges allow (least squares), from where the leg was.
"""

import numpy as np

from legsim.core.leg_geometry import LegGeometry
from legsim.task.chain_ik import LegChain, chain_ik

X_AXIS, Y_AXIS = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


def leg_chain(geo: LegGeometry, leg: int) -> LegChain:
    """The chain of leg ``leg``: the measured one for legs of another layout, else the
    abad-hip-knee chain of the module docstring (trunk frame, q = 0)."""
    if not geo.analytic:
        return LegChain(geo.chain_anchor_b[leg], geo.chain_axis_b[leg], geo.chain_foot_b[leg], geo.q_lower[leg],
                        geo.q_upper[leg])
    abad = geo.hip_pos_b[leg]
    abad_offset = np.broadcast_to(geo.abad_offset, geo.side.shape)[leg]  # one for all legs, or per leg
    hip = abad + np.array([0.0, geo.side[leg] * abad_offset, 0.0])
    knee = hip - np.array([0.0, 0.0, geo.thigh_length])
    foot = knee - np.array([0.0, 0.0, geo.shank_length])
    return LegChain(np.stack([abad, hip, knee]), np.stack([X_AXIS, Y_AXIS, Y_AXIS]), foot, geo.q_lower[leg],
                    geo.q_upper[leg])


class DampedLegIk:
    """The damped IK of each leg; ``switched`` (L,) bool: the legs it solves (set by the caller,
    e.g. CondMonitor.above); ``q_last`` (L, 3) each leg's last solution [rad] (its warm start)."""

    def __init__(self, geo: LegGeometry):
        self.geo = geo
        self.chains = [leg_chain(geo, leg) for leg in range(len(geo.side))]
        self.switched = np.zeros(len(geo.side), dtype=bool)
        self.q_last = np.full((len(geo.side), 3), np.nan)

    def overwrite(self, p_rows: np.ndarray, q_rows: np.ndarray) -> None:
        """p_rows (4k, 3) foot targets relative to the hips (row r: leg r % 4) [m], q_rows (4k, 3)
        their analytic solution [rad]: the rows of switched legs are solved again, in place, the
        first from the leg's last damped solution (or, just switched, from the analytic one), each
        later row from the row before."""
        legs = len(self.chains)
        for leg in np.flatnonzero(self.switched):
            start = self.q_last[leg] if np.all(np.isfinite(self.q_last[leg])) else q_rows[leg]
            for row in range(leg, len(p_rows), legs):
                q_rows[row], _, _ = chain_ik(self.chains[leg], p_rows[row] + self.geo.hip_pos_b[leg], start)
                start = q_rows[row]
            self.q_last[leg] = q_rows[leg]
        self.q_last[~self.switched] = np.nan  # back on the analytic IK: start afresh next time
