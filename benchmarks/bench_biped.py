"""Real-time factor of the biped walk beside the quadruped's default trot, in one process.

Runs ``biped`` (walk at 0.15 m/s: 8 sole-corner contacts, 12 motors, FOPID, walker at 100 Hz) and
``default`` (the quadruped trot with the realistic sensor/bus layer) through legsim.sim.loop.run
and prints both real-time factors and their ratio. One core, an otherwise idle machine:

    .venv/bin/python benchmarks/bench_biped.py [--duration 10] [--repeats 3]
"""

import argparse

from scenario_rtf import best_rtf, rtf


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="measurements of each (best is kept)")
    args = parser.parse_args()
    rtf("biped", 0.5), rtf("default", 0.5)  # warm-up: numba kernels load from their cache
    biped = best_rtf("biped", args.duration, args.repeats)
    quadruped = best_rtf("default", args.duration, args.repeats)
    print(f"biped walk      : {biped:8.1f}x real time")
    print(f"quadruped trot  : {quadruped:8.1f}x real time")
    print(f"ratio           : {biped / quadruped:8.2f} (biped / quadruped)")


if __name__ == "__main__":
    main()
