"""Gait schedule on a phase variable.

The gait clock holds a phase φ [cycles] that advances by f·dt; leg i is at phase
φ_i = (φ + offset_i) mod 1 and is in stance while φ_i < duty factor, in swing afterwards. Trot:
diagonal pairs (FL, RR) and (FR, RL) in phase, the pairs half a cycle apart.
"""

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from legsim.core.layout import TROT_PHASE_OFFSET


@dataclass(frozen=True)
class GaitParams:
    """step_frequency_hz: cycles per second [Hz]; duty_factor: stance fraction [-];
    phase_offset: (4,) leg phase offsets [cycles]; step_height_factor: the gait's share of the
    planner's step height [-]."""

    step_frequency_hz: float
    duty_factor: float
    phase_offset: np.ndarray = field(default_factory=TROT_PHASE_OFFSET.copy)
    step_height_factor: float = 1.0

    @property
    def stance_duration_s(self) -> float:
        return self.duty_factor / self.step_frequency_hz

    @property
    def swing_duration_s(self) -> float:
        return (1.0 - self.duty_factor) / self.step_frequency_hz


@njit(cache=True)
def leg_phase(phase: float, offset: float) -> float:
    """Phase of one leg in [0, 1) [cycles]."""
    return (phase + offset) % 1.0


@njit(cache=True)
def is_stance(leg_phase_: float, duty_factor: float) -> bool:
    """A leg is in stance for the first ``duty_factor`` of its cycle."""
    return leg_phase_ < duty_factor


@njit(cache=True)
def swing_progress_of(leg_phase_: float, duty_factor: float) -> float:
    """Swing progress of one leg, (φ - duty) / (1 - duty) clipped to [0, 1]."""
    return min(max((leg_phase_ - duty_factor) / (1.0 - duty_factor), 0.0), 1.0)
