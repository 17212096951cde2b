"""Joint references that come from outside the simulation: a policy's joint targets, a robot's
logged references replayed through the scenario's joint controller.

An ExternalReferences planner stands in the planner's place (task/plan.py): the references and
rates written into ``q_ref``/``qd_ref`` between ticks are held (zero rate: a step) and every
foot is planned as support unless ``stance`` is written. It has one gait and no response to a
leg failure or the cond(M) monitor: what to do is the outside's decision.
"""

import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.task.plan import Plan, PlannerView


class ExternalReferences:
    """q0 (n_joints,) [rad]: the references until the first ones are written; n_feet: the robot's."""

    walk_from_s = 0.0  # the command ramps from the start (it is only logged)

    def __init__(self, q0: np.ndarray, n_feet: int):
        self.q_ref = np.asarray(q0, dtype=float).copy()
        self.qd_ref = np.zeros_like(self.q_ref)
        self.stance = np.ones(n_feet, dtype=bool)

    def update(self, view: PlannerView) -> Plan:
        return Plan(view.time_s, self.q_ref.copy(), self.qd_ref.copy(), self.stance.copy())

    def set_gait(self, kind: str, t_s: float) -> str:
        raise LegsimInputError(f"gait {kind!r}: the joint references come from outside (no gaits)")

    def leg_failed(self, t_s: float, joints: np.ndarray, response: str, lie_height_m: float = 0.0,
                   lie_down_s: float = 0.0) -> list[str]:
        return []

    def conditioning(self, above: np.ndarray) -> bool:
        return False
