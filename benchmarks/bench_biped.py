"""Real-time factor of the biped walk beside the quadruped's default trot, in one process.

Runs ``biped`` (walk at 0.15 m/s: 8 sole-corner contacts, 12 motors, FOPID, walker at 100 Hz) and
``default`` (the quadruped trot with the realistic sensor/bus layer) through legsim.sim.loop.run
and prints both real-time factors and their ratio. One core, an otherwise idle machine:

    .venv/bin/python benchmarks/bench_biped.py [--duration 10] [--repeats 3]
"""

from scenario_rtf import best_pair


def main() -> None:
    biped, quadruped = best_pair(__doc__.splitlines()[0], "biped", "default", 10.0)
    print(f"biped walk      : {biped:8.1f}x real time")
    print(f"quadruped trot  : {quadruped:8.1f}x real time")
    print(f"ratio           : {biped / quadruped:8.2f} (biped / quadruped)")


if __name__ == "__main__":
    main()
