"""Where a campaign's runs execute: a local process pool or a Ray cluster, same run function.

Both call ``campaign_worker.run_task(base, task, time_limit_s)`` and hand each row to
``on_row`` in the driver as soon as it is done (the driver stores it), in completion order.

Local: a ``fork`` pool (``spawn`` where fork does not exist) of long-lived worker processes,
started before any thread (the progress bar) exists. The driver warms up first (imports and the
numba kernels, loaded from their on-disk cache), so forked workers start warm; each worker then
keeps its own compiled MuJoCo models (campaign_worker.MODELS).

Ray: ``ray.init(address)`` ("auto" finds a running cluster, "local" starts one
on this machine), a local one without the dashboard and with usage
statistics off (nothing is sent anywhere); each task is a ``ray.remote`` call of run_task.
"""

import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Callable

RowCallback = Callable[[dict], None]


@dataclass
class Backend:
    """workers: local processes; ray: a Ray address ("auto", "local", host:port) or None."""

    workers: int
    ray: str | None = None


def default_workers() -> int:
    """All cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def warm_up(base: dict, task: dict) -> None:
    """Run a short copy of the first task in the driver: loads the compiled kernels (numba's
    cache) so that forked workers inherit them; the result is discarded."""
    from legsim.app.campaign_worker import run_task

    short = dict(task, overrides={**task["overrides"], "sim.duration_s": 0.6})
    run_task(base, short, None)


def run_local(base: dict, tasks: list[dict], workers: int, time_limit_s: float | None, on_row: RowCallback,
              started: Callable[[], None] = lambda: None) -> None:
    """Run ``tasks`` on ``workers`` processes; ``started()`` is called once they all exist."""
    from legsim.app.campaign_worker import run_task

    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    if tasks and context.get_start_method() == "fork":
        warm_up(base, tasks[0])
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        pending = {pool.submit(run_task, base, task, time_limit_s) for task in tasks}
        started()
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                on_row(future.result())


def run_ray(address: str, base: dict, tasks: list[dict], time_limit_s: float | None, on_row: RowCallback,
            started: Callable[[], None] = lambda: None) -> None:
    """Run ``tasks`` on the Ray cluster at ``address`` (host:port, "auto" or "local")."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray

    from legsim.app.campaign_worker import run_task

    connected_here = not ray.is_initialized()
    if connected_here and address == "local":  # a one-machine Ray instance started for this campaign
        ray.init(include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    elif connected_here:
        ray.init(address=address, logging_level="WARNING", log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_task)
        base_ref = ray.put(base)
        pending = [remote.remote(base_ref, task, time_limit_s) for task in tasks]
        started()
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                on_row(ray.get(ref))
    finally:
        if connected_here:
            ray.shutdown()
