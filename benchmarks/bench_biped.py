"""Real-time factor of the biped walk beside the quadruped's default trot, in one process.

Runs ``biped`` (walk at 0.15 m/s: 8 sole-corner contacts, 12 motors, FOPID, walker at 100 Hz) and
``default`` (the quadruped trot with the realistic sensor/bus layer) through legsim.sim.loop.run
and prints both real-time factors and their ratio. One core, an otherwise idle machine:

    .venv/bin/python benchmarks/bench_biped.py [--duration 10] [--repeats 3]
"""

import argparse

import numpy as np

from legsim.app.scenarios import load_config
from legsim.sim.loop import run


def rtf(scenario: str, duration_s: float) -> float:
    """Real-time factor of one run of ``scenario`` (model building excluded)."""
    _, cfg = load_config(scenario, [], 0, duration_s)
    outcome = run(cfg, np.random.default_rng(0))
    assert outcome.status == "ok", outcome.message
    summary = outcome.summary
    return summary["realtime_factor"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="measurements of each (best is kept)")
    args = parser.parse_args()
    rtf("biped", 0.5), rtf("default", 0.5)  # warm-up: numba kernels load from their cache
    biped = max(rtf("biped", args.duration) for _ in range(args.repeats))
    quadruped = max(rtf("default", args.duration) for _ in range(args.repeats))
    print(f"biped walk      : {biped:8.1f}x real time")
    print(f"quadruped trot  : {quadruped:8.1f}x real time")
    print(f"ratio           : {biped / quadruped:8.2f} (biped / quadruped)")


if __name__ == "__main__":
    main()
