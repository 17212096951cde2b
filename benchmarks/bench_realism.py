"""Real-time factor of the default scenario with all realism on against the `ideal` scenario
(sensors, buses, estimator and actuator models off), in one process. Target: realism keeps
>= 0.7x the ideal real-time factor:

    .venv/bin/python benchmarks/bench_realism.py [--duration 5] [--repeats 3]
"""

from scenario_rtf import best_pair


def main() -> None:
    ideal, realistic = best_pair(__doc__.splitlines()[0], "ideal", "default", 5.0)
    print(f"ideal (realism off) : {ideal:6.1f}x real time")
    print(f"default (realism on): {realistic:6.1f}x real time")
    print(f"ratio               : {realistic / ideal:6.3f} (target >= 0.7)")


if __name__ == "__main__":
    main()
