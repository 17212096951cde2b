"""Real-time factor of the default scenario with all realism on against the `ideal` scenario
(sensors, buses, estimator and actuator models off), in one process. Target: realism keeps
>= 0.7x the ideal real-time factor:

    .venv/bin/python benchmarks/bench_realism.py [--duration 5] [--repeats 3]
"""

import argparse

from scenario_rtf import best_rtf, rtf


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each (best is kept)")
    args = parser.parse_args()
    for scenario in ("ideal", "default"):
        rtf(scenario, 0.5)  # warm-up: numba kernels load from their cache
    ideal = best_rtf("ideal", args.duration, args.repeats)
    realistic = best_rtf("default", args.duration, args.repeats)
    print(f"ideal (realism off) : {ideal:6.1f}x real time")
    print(f"default (realism on): {realistic:6.1f}x real time")
    print(f"ratio               : {realistic / ideal:6.3f} (target >= 0.7)")


if __name__ == "__main__":
    main()
