"""Footstep plan for a forward velocity command, and the ZMP reference it implies.

Feet start side by side, ``width`` apart, at x = 0 (index 0 = left, 1 = right). From ``start_s`` on,
step k (k = 0 .. n−1) lasts ``step_s``: a double support of ``double_support_s`` in which the ZMP
moves linearly from the previous support to the support foot of step k (left for even k), then a
single support on it while the other foot swings ``2·length`` ahead of where it was (the first
step: ``length``), so the feet advance on average ``length`` per step and the robot at
length/step_s [m/s]. After the last step the ZMP returns to the middle of the feet in one double
support and stays there. The single-support ZMP may sit ``outward_m`` outside the support foot's
centre: a wider planned sway, for a robot whose compliant joints sway less than planned.
"""

from dataclasses import dataclass

import numpy as np

LEFT, RIGHT = 0, 1


@dataclass(frozen=True)
class FootstepPlan:
    """start_s [s]; step_s, double_support_s [s]; support (n,) support foot per step (0 left,
    1 right); feet_xy (n + 1, 2, 2): both feet's (x, y) [m] before step k (row k) and at the end
    (row n); zmp_t (m,) [s] and zmp_xy (m, 2) [m]: knots of the piecewise-linear ZMP reference."""

    start_s: float
    step_s: float
    double_support_s: float
    support: np.ndarray
    feet_xy: np.ndarray
    zmp_t: np.ndarray
    zmp_xy: np.ndarray

    @property
    def n_steps(self) -> int:
        return len(self.support)

    @property
    def end_s(self) -> float:
        """When the last step ends [s]."""
        return self.start_s + self.n_steps * self.step_s


def plan_footsteps(speed_m_s: float, step_s: float, double_support_fraction: float, width_m: float,
                   start_s: float, end_s: float, outward_m: float = 0.0) -> FootstepPlan:
    """Steps of length speed·step_s from start_s until the last that ends by end_s [s]; the single-
    support ZMP sits outward_m [m] outside the support foot's centre (away from the other foot)."""
    length = speed_m_s * step_s
    n = max(int(np.floor((end_s - start_s) / step_s)), 0)
    ds = double_support_fraction * step_s
    feet = np.zeros((n + 1, 2, 2))
    feet[0, :, 1] = [width_m / 2, -width_m / 2]
    support = np.arange(n) % 2  # left first: the right foot swings
    for k in range(n):
        feet[k + 1] = feet[k]
        swing = 1 - support[k]
        feet[k + 1, swing, 0] = feet[k, support[k], 0] + length
    t, xy = [0.0, start_s], [feet[0].mean(axis=0)] * 2
    for k in range(n):
        t0 = start_s + k * step_s
        t += [t0 + ds, t0 + step_s]
        xy += [feet[k, support[k]] + [0.0, np.sign(feet[k, support[k], 1]) * outward_m]] * 2
    t.append(start_s + n * step_s + ds)
    xy.append(feet[n].mean(axis=0))
    return FootstepPlan(start_s, step_s, ds, support, feet, np.array(t), np.array(xy))


def zmp_reference(plan: FootstepPlan, times_s: np.ndarray) -> np.ndarray:
    """(len(times_s), 2) reference ZMP [m] at the given times [s] (held beyond the last knot)."""
    return np.stack([np.interp(times_s, plan.zmp_t, plan.zmp_xy[:, a]) for a in range(2)], axis=1)
