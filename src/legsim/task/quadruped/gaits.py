"""The gait the planner runs, from core/gaits.py's table and the config, and the fixed phase clock
that changes gaits by blending (``gait.schedule``, ``Loop.set_gait``).

Fixed clock: φ = round(n·f·dt, 9) after n planner ticks (an integer count: accumulating f·dt
drifts), leg i at (φ + offset_i) mod 1. A gait change at tick n0 blends, over one cycle of the old
gait (T = 1/f_old), the offsets along the shorter way round (Δ_i = offset_new − offset_old wrapped
to [−1/2, 1/2)), the duty factor and the frequency linearly in time,

    offset_i(t) = offset_old,i + w·Δ_i,  duty(t), f(t) likewise,  w = min(1, (t − t0)/T),

and φ accumulates f(t)·dt while it blends. With |Δ_i| ≤ 1/2 over one cycle every leg's phase
keeps running forwards (at 0.5 .. 1.5 times the rate), so no leg steps backwards in its cycle.
"""

import numpy as np

from legsim.core.gaits import GaitPattern
from legsim.task.quadruped.gait import GaitParams


def gait_params(pattern: GaitPattern) -> GaitParams:
    """The planner's GaitParams of a pattern (frequency, duty, offsets)."""
    return GaitParams(pattern.step_frequency_hz, pattern.duty_factor, pattern.offsets(), pattern.step_height_factor)


def wrapped(delta_cycles: np.ndarray) -> np.ndarray:
    """Phase differences (k,) [cycles] wrapped to [−1/2, 1/2)."""
    return (np.asarray(delta_cycles, dtype=float) + 0.5) % 1.0 - 0.5


class FixedClock:
    """The planner's phase clock: gait the target GaitParams, dt the planner tick [s]."""

    def __init__(self, gait: GaitParams, dt: float):
        self.dt = dt
        self.start(gait)

    def start(self, gait: GaitParams) -> None:
        """Restart at phase 0 on ``gait`` (no blend)."""
        self.gait = gait
        self.offsets = np.asarray(gait.phase_offset, dtype=float).copy()
        self.duty, self.frequency = float(gait.duty_factor), float(gait.step_frequency_hz)
        self._anchor_tick, self._anchor_phase, self._last_tick = 0, 0.0, 0
        self._blend: tuple | None = None  # (start tick, ticks, offsets0, Δ, duty0, f0)
        self.phase = 0.0

    def change(self, gait: GaitParams, tick: int) -> None:
        """From ``tick`` on, blend to ``gait`` over one cycle of the current one."""
        ticks = max(1, round(1.0 / (self.frequency * self.dt)))
        delta = wrapped(np.asarray(gait.phase_offset, dtype=float) - self.offsets)
        self._blend = (tick, ticks, self.offsets.copy(), delta, self.duty, self.frequency)
        self._anchor_phase = self.phase
        self.gait = gait

    def advance(self, tick: int) -> float:
        """The phase φ at ``tick`` [cycles] (ticks since start, called once per tick in order);
        updates offsets (4,), duty and frequency."""
        if self._blend is None:
            self.phase = self._anchor_phase + round((tick - self._anchor_tick) * self.frequency * self.dt, 9)
            self._last_tick = tick
            return self.phase
        t0, ticks, offsets0, delta, duty0, f0 = self._blend
        w = min(1.0, (tick - t0) / ticks)
        self.offsets = offsets0 + w * delta
        self.duty = duty0 + w * (self.gait.duty_factor - duty0)
        self.phase += (tick - self._last_tick) * self.frequency * self.dt
        self._last_tick = tick
        self.frequency = f0 + w * (self.gait.step_frequency_hz - f0)
        if w >= 1.0:  # blended: back on an integer count from here
            self.offsets = np.asarray(self.gait.phase_offset, dtype=float) % 1.0
            self._blend, self._anchor_tick, self._anchor_phase = None, tick, self.phase
        return self.phase

    def leg_phases(self) -> np.ndarray:
        """(4,) each leg's phase now [cycles, 0..1)."""
        return (self.phase + self.offsets) % 1.0

