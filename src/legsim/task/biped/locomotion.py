"""The biped's planner as the loop drives it (task/plan.py's Planner): the ZMP-preview walker of
task/biped/walker.py on the loop's view.

The walker's inputs: the COM and its velocity from the view (the estimate's trunk pose with the
model's COM offset at the encoder angles; task/plan.py), the centre of pressure of the foot
forces as the measured ZMP, and the torso's estimated yaw. Its footstep plan is fixed at the
start (``command.vx`` from ``biped.walk_start_s`` on): the biped has one gait, and a leg failure
leaves it walking on what it has (there is no lie-down for a biped).
"""

import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.task.biped.walker import BipedWalker
from legsim.task.plan import Plan, PlannerView


class BipedPlanner:
    def __init__(self, walker: BipedWalker):
        self.walker = walker
        self.walk_from_s = walker.p.start_s

    def update(self, view: PlannerView) -> Plan:
        p = self.walker.update(view.time_s, view.com_w[:2], view.com_vel_w[:2], view.cop_w,
                               float(view.state.base_rpy[2]))
        return Plan(p.time_s, p.q_ref, p.qd_ref, p.stance, com_ref_w=p.com_ref, zmp_ref_w=p.zmp_ref)

    def set_gait(self, kind: str, t_s: float) -> str:
        raise LegsimInputError(f"gait {kind!r}: the biped walks the footstep plan it made at the start "
                               "(one gait, no changes while running)")

    def leg_failed(self, t_s: float, joints: np.ndarray, response: str, lie_height_m: float = 0.0,
                   lie_down_s: float = 0.0) -> list[str]:
        if response == "lie_down":
            return ["no lie-down for the biped: it keeps walking its pattern"]
        return []

    def conditioning(self, above: np.ndarray) -> bool:
        return False  # the walker's IK already falls back to damped least squares out of reach
