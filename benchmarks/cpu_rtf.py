"""CPU-time real-time factors: simulated seconds per second of this process's CPU time
(time.process_time), which a shared, loaded machine disturbs far less than the wall clock. For
comparing two commits one after the other on the same machine:

    PYTHONPATH=/path/to/checkout/src .venv/bin/python benchmarks/cpu_rtf.py [--repeats 3]

Prints the best of the repeats for the default trot, the biped walk as configured (every realism
model on), the biped with sensors, buses and estimator off (`--set`s below), bare mj_step on the
default model with zero control, and the trot's ratio to bare MuJoCo.
"""

import argparse
import time

import mujoco
import numpy as np

from legsim.app.scenarios import load_config
from legsim.sim.loop import run
from legsim.sim.rig import assemble

SENSING_OFF = ["sensors.encoder.enabled=false", "sensors.imu.enabled=false", "sensors.calibration.enabled=false",
               "buses.enabled=false", 'estimation.estimator="ground_truth"']
DURATION_S = 4.0


def cpu_rtf(scenario: str, sets: list[str], duration_s: float) -> float:
    """Simulated seconds per CPU second of one run of ``scenario`` (seed 0)."""
    _, cfg = load_config(scenario, sets, 0, duration_s)
    start = time.process_time()
    outcome = run(cfg, np.random.default_rng(0))
    spent = time.process_time() - start
    if outcome.status != "ok":
        raise SystemExit(f"{scenario}: {outcome.status} ({outcome.message})")
    return duration_s / spent


def bare_cpu_rtf(duration_s: float) -> float:
    """The same for mj_step on the default model from its standing pose, zero control."""
    _, cfg = load_config("default", [], 0, duration_s)
    rig = assemble(cfg)
    model = rig.plant.model
    data = mujoco.MjData(model)
    data.qpos[:] = rig.qpos0
    start = time.process_time()
    for _ in range(round(duration_s / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return duration_s / (time.process_time() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    repeats = parser.parse_args().repeats
    cpu_rtf("default", [], 1.0), cpu_rtf("biped", [], 1.0)  # compile or load the kernels first
    cases = {"default trot": lambda: cpu_rtf("default", [], DURATION_S),
             "biped walk": lambda: cpu_rtf("biped", [], DURATION_S),
             "biped, sensing off": lambda: cpu_rtf("biped", SENSING_OFF, DURATION_S),
             "bare MuJoCo": lambda: bare_cpu_rtf(DURATION_S)}
    best = {name: max(case() for _ in range(repeats)) for name, case in cases.items()}
    for name, value in best.items():
        print(f"{name:20s}: {value:7.2f}x real time (CPU)")
    print(f"{'trot / bare':20s}: {best['default trot'] / best['bare MuJoCo']:7.4f}")


if __name__ == "__main__":
    main()
