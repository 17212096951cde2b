"""The CPG phase source (task/quadruped/cpg.py): locking from random phases, the decay rate of
the linearised network, a change of target pattern, the terrain factor."""

import numpy as np
import pytest

from legsim.core.gaits import GAIT_PATTERNS
from legsim.task.quadruped.cpg import (
    OSCILLATORS,
    CpgClock,
    ground_slope,
    pattern_error,
    terrain_factor,
)
from legsim.task.quadruped.gaits import gait_params

DT = 0.01  # [s] planner tick
TROT = gait_params(GAIT_PATTERNS["trot"])  # 2.5 Hz
K = 0.5  # seed 002's coupling


def run_clock(clock: CpgClock, seconds: float, start_tick: int = 1) -> list[float]:
    """Advance ``clock`` for ``seconds``; the pattern error after each tick [cycles]."""
    errors = []
    for tick in range(start_tick, start_tick + round(seconds / DT)):
        clock.advance(tick)
        errors.append(pattern_error(clock.phases_cycles(), clock.gait.phase_offset))
    return errors


@pytest.mark.parametrize("oscillator", OSCILLATORS)
def test_twenty_random_starts_lock_to_the_trot_within_three_cycles(oscillator):
    """From 20 seeded uniform random phase sets, k = 0.5: every leg pair within 0.05 cycle of the
    trot's phase differences after 3 cycles (1.2 s at 2.5 Hz)."""
    rng = np.random.default_rng(16)
    finals = [run_clock(CpgClock(TROT, DT, oscillator, K, rng.uniform(0, 1, 4)), 3 / 2.5)[-1] for _ in range(20)]
    assert max(finals) < 0.05, finals


@pytest.mark.parametrize("oscillator", ["kuramoto", "hopf"])
def test_phase_errors_decay_at_the_linearised_networks_eigenvalue(oscillator):
    """Linearised about the locked trot, ė = J e with J = −(kω/N)·L, L the Laplacian of the
    complete graph on N = 4 legs: J's eigenvalues 0 (the common phase) and −kω (three times). A
    small perturbation's pattern error then decays as exp(−kω t): the fitted rate over 0.2 ..
    0.8 s equals the eigenvalue within 5 %."""
    omega, n = 2 * np.pi * TROT.step_frequency_hz, 4
    laplacian = n * np.eye(n) - np.ones((n, n))
    eigenvalues = np.sort(np.linalg.eigvals(-(K * omega / n) * laplacian).real)
    np.testing.assert_allclose(eigenvalues, [-K * omega] * 3 + [0.0], atol=1e-9)
    start = TROT.phase_offset + np.array([0.01, -0.006, 0.004, -0.008])
    errors = np.array(run_clock(CpgClock(TROT, DT, oscillator, K, start), 0.8))
    t = DT * np.arange(1, len(errors) + 1)
    window = t >= 0.2
    rate = np.polyfit(t[window], np.log(errors[window]), 1)[0]
    assert rate == pytest.approx(eigenvalues[0], rel=0.05)


@pytest.mark.parametrize("oscillator", OSCILLATORS)
def test_a_new_target_pattern_changes_the_gait(oscillator):
    """Locked in trot, told pace: within 3 cycles of the change the legs hold the pace's
    differences (0.05 cycle), having left the trot's (error 0.5 before)."""
    clock = CpgClock(TROT, DT, oscillator, K)
    run_clock(clock, 0.4)
    pace = gait_params(GAIT_PATTERNS["pace"])
    assert pattern_error(clock.phases_cycles(), pace.phase_offset) == pytest.approx(0.5, abs=0.01)
    clock.change(pace, 41)
    errors = run_clock(clock, 3 / 2.5, start_tick=41)
    assert errors[-1] < 0.05


def test_without_coupling_the_phases_stay_where_they_start():
    """k = 0: θ̇_i = ω for every leg, the differences never change (the coupling does the locking)."""
    start = np.array([0.0, 0.2, 0.7, 0.4])
    clock = CpgClock(TROT, DT, "kuramoto", 0.0, start)
    errors = run_clock(clock, 1.2)
    assert errors[-1] == pytest.approx(pattern_error(start, TROT.phase_offset), abs=1e-9)


def test_terrain_factor_follows_slope_and_roughness():
    """k_terrain = clip(1 + max(0, α − 5°)/20°·0.5 + σ/0.04·0.25, 0.1, 1.5): 1 on flat ground and up
    to 5°, 1.25 at 15°, capped at 1.5; σ = 2 cm adds 0.125."""
    assert terrain_factor(0.0, 0.0) == 1.0 and terrain_factor(np.radians(5), 0.0) == 1.0
    assert terrain_factor(np.radians(15), 0.0) == pytest.approx(1.25)
    assert terrain_factor(np.radians(60), 0.1) == 1.5
    assert terrain_factor(0.0, 0.02) == pytest.approx(1.125)


def test_ground_slope_of_feet_on_a_plane():
    """Four feet on z = tan(10°)·x: slope 10°, no roughness; one foot 2 cm up: σ > 0."""
    xy = np.array([[0.19, 0.13], [0.19, -0.13], [-0.19, 0.13], [-0.19, -0.13]])
    feet = np.column_stack([xy, np.tan(np.radians(10)) * xy[:, 0]])
    slope, rough = ground_slope(feet)
    assert np.degrees(slope) == pytest.approx(10.0) and rough == pytest.approx(0.0, abs=1e-12)
    feet[0, 2] += 0.02
    assert ground_slope(feet)[1] == pytest.approx(0.005, abs=1e-9)  # residuals ±0.005 m on a 4-point fit
