"""Config of the runtime cond(M) monitor (top-level key ``cond_monitor``, task/quadruped/cond_monitor.py):
the condition number of each leg's 3 × 3 joint block of the mass matrix at the planner rate
(seed 003 §2.3: cond(M) > 100 called for another mode), logged as ``<leg>_cond_M``, an event at
each crossing, and the response: the leg plans with the damped numeric IK while it stays above."""

from legsim.core.config.base import Bool, Num, Section, field


class CondMonitorConfig(Section):
    enabled: Bool = field(True, "-", "monitor cond(M) of each leg's joint block at the planner rate (column <leg>_cond_M)")
    threshold: Num = field(100.0, "-", "cond(M_leg) above which a leg counts as ill-conditioned (seed 003 §2.3)",
                           gt=1, le=1e12)
    release: Num = field(0.8, "-", "hysteresis: a leg above comes back below release x threshold", gt=0, le=1)
    damped_ik: Bool = field(True, "-", "a leg above plans with the damped numeric IK (Levenberg-Marquardt) until released")
