"""Real-time factor of one built-in scenario's run, for the benchmark scripts beside this file."""

import numpy as np

from legsim.app.scenarios import load_config
from legsim.sim.loop import run


def rtf(scenario: str, duration_s: float) -> float:
    """Real-time factor of one run of ``scenario`` at its own seed (model building excluded)."""
    _, cfg = load_config(scenario, [], None, duration_s)
    outcome = run(cfg, np.random.default_rng(cfg.sim.seed))
    assert outcome.status == "ok", f"{scenario}: {outcome.message}"
    return outcome.summary["realtime_factor"]


def best_rtf(scenario: str, duration_s: float, repeats: int) -> float:
    """The best real-time factor of ``repeats`` runs (the least disturbed by other load)."""
    return max(rtf(scenario, duration_s) for _ in range(repeats))
