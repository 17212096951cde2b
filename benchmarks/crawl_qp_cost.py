"""The crawl's COM QP (task/quadruped/com_plan.py) as a share of the loop: a crawl run with the
time spent in CrawlComPlanner.plan (the support preview, the QP's matrices and DAQP) summed by
a wrapper, against the run's wall time (numba's compile time left out: the kernels are warmed
by a short run first).

    .venv/bin/python benchmarks/crawl_qp_cost.py [--duration 10]
"""

import argparse
import time

import numpy as np

from legsim.app.scenarios import load_config
from legsim.sim.loop import run
from legsim.task.quadruped.com_plan import CrawlComPlanner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    sets = ['gait.kind="crawl"', "command.vx=0.1"]
    run(load_config("default", sets, 0, 0.3)[1], np.random.default_rng(0))  # compile and import
    spent = [0.0]
    plan = CrawlComPlanner.plan

    def timed(self, *a, **k):
        start = time.perf_counter()
        plan(self, *a, **k)
        spent[0] += time.perf_counter() - start

    CrawlComPlanner.plan = timed
    _, cfg = load_config("default", sets, 0, args.duration)
    start = time.perf_counter()
    outcome = run(cfg, np.random.default_rng(0))
    wall = time.perf_counter() - start - outcome.summary.get("compile_s", 0.0)
    print(f"crawl {args.duration:g} s: status {outcome.status}, loop wall {wall:.2f} s, COM QP {spent[0]:.2f} s "
          f"= {100 * spent[0] / wall:.1f} % of the loop, real-time factor {outcome.summary['realtime_factor']:.2f}")


if __name__ == "__main__":
    main()
