"""Joint torques that come from outside the simulation: a controller on a board over the bridge,
an FMU's input, a reinforcement-learning policy, a robot's logged torques replayed on the twin.

The loop keeps its place for the controller: the command is set between control ticks
(``command``), or at the tick itself by ``on_tick`` (a lock-step outside such as the bridge: it
sees the tick's references, feedback and feed-forward and writes ``command`` before it is
read), and ``step`` returns it saturated at the torque limit like any controller's (the
safety monitor around it still trips on NaN, range and speed violations). The model
feed-forward is not added: the outside controller owns the whole command.
"""

from typing import Callable

import numpy as np

from legsim.control.base import JointController, JointFeedback, JointReference


class ExternalTorques(JointController):
    """torque_limit (n,) [N·m]; dt [s] the control period. ``command`` (n,) [N·m] is held until
    the next one is written (zero until the first); ``on_tick(ref, fb, tau_ff)``, when set, is
    called at each tick before the command is read."""

    def __init__(self, torque_limit: np.ndarray, dt: float):
        super().__init__(torque_limit, dt)
        self.command = np.zeros(self.n)
        self.on_tick: Callable[[JointReference, JointFeedback, np.ndarray], None] | None = None

    def reset(self) -> None:
        self.command[:] = 0.0
        self.torque[:] = 0.0

    def step(self, ref: JointReference, fb: JointFeedback, tau_ff: np.ndarray) -> np.ndarray:
        if self.on_tick is not None:
            self.on_tick(ref, fb, tau_ff)
        np.clip(self.command, -self.torque_limit, self.torque_limit, out=self.torque)
        diff = ref.q - fb.q
        self.error_sq = float(diff @ diff)
        return self.torque
