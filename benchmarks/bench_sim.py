"""Speed of the full stack against bare MuJoCo, in one process (ratios, not absolute times).

Runs the default scenario through ``legsim.sim.loop.run`` (contact layer, motors, planner, joint
PID, logging), then steps the same compiled model with plain ``mujoco.mj_step`` at the same
physics step and zero control (the robot collapses onto MuJoCo's own trunk/leg contacts), and
prints both real-time factors and their ratio. Run it on an otherwise idle machine:

    .venv/bin/python benchmarks/bench_sim.py [--duration 10] [--repeats 3]
"""

import argparse
import time

import mujoco
import numpy as np

from legsim.core.config.io import build_config
from legsim.sim.rig import assemble
from legsim.sim.loop import run


def full_stack_rtf(duration_s: float) -> float:
    """Real-time factor of the default scenario's loop (model building excluded)."""
    outcome = run(build_config({"sim": {"duration_s": duration_s}}), np.random.default_rng(0))
    assert outcome.status == "ok", outcome.message
    return outcome.summary["realtime_factor"]


def bare_mujoco_rtf(duration_s: float) -> float:
    """Real-time factor of mj_step on the same compiled model, same timestep, zero control."""
    rig = assemble(build_config({}))
    model, data = rig.plant.model, mujoco.MjData(rig.plant.model)
    data.qpos[:] = rig.qpos0
    steps = round(duration_s / model.opt.timestep)
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return duration_s / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="measurements of each (best is kept)")
    args = parser.parse_args()
    full_stack_rtf(0.5)  # warm-up: numba kernels load from their cache
    full = max(full_stack_rtf(args.duration) for _ in range(args.repeats))
    bare = max(bare_mujoco_rtf(args.duration) for _ in range(args.repeats))
    print(f"full stack  : {full:8.1f}x real time")
    print(f"bare MuJoCo : {bare:8.1f}x real time")
    print(f"ratio       : {full / bare:8.3f} of the bare MuJoCo rate")


if __name__ == "__main__":
    main()
