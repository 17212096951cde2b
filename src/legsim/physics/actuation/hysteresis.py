"""Magnetic hysteresis of the torque-current map: a Prandtl–Ishlinskii operator (seed 002 §2.2,
seed 003 §6.3).

The seeds measured a hysteresis loop in a motor's torque-current curve and modelled it with a
(simplified) Preisach model fitted to the measured loop. legsim uses the Prandtl–Ishlinskii (PI)
operator, a weighted sum of play operators on the winding current i [A]:

    H[i](t) = Σ_k w_k · P_(r_k)[i](t),    P_r:  p_k = min(max(p_(k−1), i_k − r), i_k + r),

with play radii r_k ≥ 0 [A] (a radius of 0 is the identity: the reversible part of the loop) and
weights w_k ≥ 0 scaled to Σ w_k = 1, so that the loop's slope stays the motor's Kt·N. After a
reversal, play k holds until i has moved by 2 r_k, so the output's slope grows back from the
reversible weight to 1 and the branches of a loop that goes beyond the largest radius are
2 d = 2 Σ w_k r_k apart in current at every torque (d: half the loop's width). One play of radius
h/2 is the single-play model legsim used before; the default is five plays of equal weight with
radii evenly from 0 to h (core/config/actuator.py): the same width h, rounded corners.

Why PI and not a general Preisach weight table μ(α, β) over relay thresholds α ≥ β: a play of
radius r is the Preisach superposition of the relays on the line α − β = 2r with uniform weight,
so a PI operator is a Preisach operator and keeps its properties — return-point memory
(wiping-out), congruent minor loops between the same input extrema, rate independence — and two
more a motor needs: one measured torque-current loop identifies its weights (one per radius, a
linear non-negative least-squares fit, analysis/hysteresis_fit.py; a weight table over (α, β)
needs first-order reversal curves, which a motor's torque test rarely records), and its inverse is
again a PI operator in closed form (tests/test_hysteresis.py), for a drive that compensates it.
What PI cannot represent: loops are point-symmetric about the origin, and the branches stay 2 d
apart at any current beyond the largest radius (a Preisach table bounded at saturation would
close the loop there; the seed says its loop is visible below 80 % of the rated current).

No current, no torque (the torque is flux times current): the torque-making current is

    y = i + min(1, |i|/d) · (H[i] − i),

H itself for |i| ≥ d, and within |i| < d pinched towards the current; since |H − i| ≤ d,
|y − i| ≤ |i| there: never a torque against the current, none at i = 0. τ = Kt·N·y.
"""

from dataclasses import dataclass
from math import copysign
from typing import NamedTuple

import numpy as np
from numba import njit


class PlayTable(NamedTuple):
    """The PI operator's parameters as the kernels take them: play radii (K,) [A] and weights
    (K,) [-], and the pinch current d = Σ w_k r_k [A]."""

    radii_a: np.ndarray
    weights: np.ndarray
    pinch_a: float


@dataclass(frozen=True)
class HysteresisParams:
    """Play radii r_k [A] (≥ 0) and relative weights w_k (≥ 0, positive sum) of the PI operator."""

    radii_a: tuple[float, ...]
    weights: tuple[float, ...]

    def table(self) -> PlayTable:
        """The kernels' PlayTable, weights scaled to sum 1."""
        radii, weights = np.asarray(self.radii_a, float), np.asarray(self.weights, float)
        weights = weights / weights.sum()
        return PlayTable(radii, weights, float(weights @ radii))


NO_HYSTERESIS = PlayTable(np.zeros(1), np.ones(1), 0.0)  # one play of radius 0: y = i exactly


@njit(cache=True, inline="always")
def play(state_a, current_a, radius_a):
    """The play operator's new state [A] from its previous state, the input current and its radius [A]."""
    return min(max(state_a, current_a - radius_a), current_a + radius_a)


@njit(cache=True)
def operator_step(table, current_a, plays_a):
    """H[i] [A] for the input current [A]; advances the plays' states (K,) [A] in place."""
    out = 0.0
    for k in range(table.radii_a.shape[0]):
        plays_a[k] = play(plays_a[k], current_a, table.radii_a[k])
        out += table.weights[k] * plays_a[k]
    return out


@njit(cache=True)
def torque_current(table, current_a, plays_a):
    """The torque-making current y [A] (module docstring); advances the plays (K,) [A]."""
    h = operator_step(table, current_a, plays_a)
    if abs(current_a) >= table.pinch_a:
        return h
    # i·(1 + sign(i)·(H − i)/d), the factor in [0, 2]: clipped at 0 against round-off
    return current_a * max(0.0, 1.0 + copysign(1.0, current_a) * (h - current_a) / table.pinch_a)


@njit(cache=True)
def play_states(radii_a, current_a):
    """States (T, K) [A] of plays with radii (K,) [A] driven by the current sequence (T,) [A]
    from the demagnetised state (every play at 0)."""
    states = np.empty((current_a.shape[0], radii_a.shape[0]))
    plays = np.zeros(radii_a.shape[0])
    for t in range(current_a.shape[0]):
        for k in range(radii_a.shape[0]):
            plays[k] = play(plays[k], current_a[t], radii_a[k])
        states[t] = plays
    return states


@njit(cache=True)
def torque_current_response(table, current_a):
    """y (T,) [A] along the current sequence (T,) [A] from the demagnetised state."""
    plays = np.zeros(table.radii_a.shape[0])
    out = np.empty(current_a.shape[0])
    for t in range(current_a.shape[0]):
        out[t] = torque_current(table, current_a[t], plays)
    return out
