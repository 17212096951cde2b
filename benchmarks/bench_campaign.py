"""Campaign throughput: a 40-run sweep on 1 and on 2 local workers, and the per-run overhead.

    python benchmarks/bench_campaign.py [--runs 40] [--duration 10]

Prints, measured in this process:
- the wall time of one default run (the reference), in the driver after a warm-up;
- the sweep's wall time with 1 and with 2 workers, and the throughput ratio T1 / T2 (target >= 1.8);
- the per-run overhead with 1 worker, (T1 - sum of the runs' own loop times) / runs: process
  start, config resolution, assembling the rig (model from the worker's cache), the result
  write and the queueing, as a share of the default run (target < 5 %);
- what the model cache saves: assembling with a fresh compile vs from the cache.
The machine is shared: run it when it is otherwise idle, the 2-worker figure needs both cores.
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from legsim.app import campaign_store as store
from legsim.app.campaign_backend import Backend
from legsim.app.campaign_run import execute
from legsim.app.campaign_spec import base_table, make_tasks, sweep_overrides
from legsim.app.scenarios import load_config, read_scenario
from legsim.physics.model_cache import ModelCache
from legsim.sim.assemble import assemble
from legsim.sim.loop import run


def sweep_wall_s(base: dict, tasks: list[dict], workers: int, out: Path) -> tuple[float, list[dict]]:
    spec = {"kind": "sweep", "scenario": "default", "base": base, "tasks": tasks, "time_limit_s": 600.0,
            "options": {}}
    folder = store.create(out, f"bench-{workers}", spec)
    start = time.perf_counter()
    rows = execute(folder, spec, Backend(workers), quiet=True)
    return time.perf_counter() - start, rows


def assemble_ms(cfg, models: ModelCache | None, repeats: int = 50) -> float:
    start = time.perf_counter()
    for _ in range(repeats):
        assemble(cfg, models)
    return (time.perf_counter() - start) / repeats * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time per run [s]")
    args = parser.parse_args()
    _, cfg = load_config("default", [], 0, None)
    run(load_config("default", [], 0, 0.6)[1], np.random.default_rng(0))  # warm-up: numba kernels loaded
    start = time.perf_counter()
    run(cfg, np.random.default_rng(0))
    default_s = time.perf_counter() - start
    _, raw = read_scenario("default")
    base = base_table(raw, [], args.duration)
    overrides = sweep_overrides([f"control.pid.kp=60:{60 + 2 * (args.runs - 1)}:2"], [], None, 0)
    tasks = make_tasks(base, overrides, [0])
    with tempfile.TemporaryDirectory() as tmp:
        t1, rows1 = sweep_wall_s(base, tasks, 1, Path(tmp))
        t2, rows2 = sweep_wall_s(base, tasks, 2, Path(tmp))
    loop_s = sum(r["wall_time_s"] for r in rows1)
    overhead_s = (t1 - loop_s) / args.runs
    models = ModelCache()
    fresh, cached = assemble_ms(cfg, None), assemble_ms(cfg, models)
    same = all(a["distance_m"] == b["distance_m"] for a, b in zip(rows1, rows2))
    print(f"default run ({cfg.sim.duration_s:g} s simulated): {default_s:.2f} s wall")
    print(f"{args.runs}-run sweep of {args.duration:g} s runs: 1 worker {t1:.1f} s, 2 workers {t2:.1f} s")
    print(f"throughput ratio 2 workers / 1 worker: {t1 / t2:.2f}x (target >= 1.8x); identical rows: {same}")
    print(f"per-run overhead (1 worker): {overhead_s * 1e3:.0f} ms = {overhead_s / default_s:.1%} of a default run"
          " (target < 5%)")
    print(f"assemble: {fresh:.2f} ms with a fresh compile, {cached:.2f} ms from the worker's model cache")


if __name__ == "__main__":
    main()
