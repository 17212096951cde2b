"""Where a campaign's runs execute: a local process pool or a Ray cluster, same run function.

A runner (``runner(backend, ...)``, a context manager) runs batches of tasks: its
``run(tasks, on_row, submitted)`` calls ``campaign_worker.run_task(base, task, time_limit_s)``
for each on the backend and hands each row to ``on_row`` in the driver as soon as it is done
(the driver stores it), in completion order.

Local: a ``fork`` pool (``spawn`` where fork does not exist) of long-lived worker processes,
forked at the first batch, before any thread (the progress bar) exists. The driver warms up
first (imports and the numba kernels, loaded from their on-disk cache), so forked workers start
warm; each worker then keeps its own compiled MuJoCo models (campaign_worker.MODELS). Workers die
with the driver, even when it is killed (campaign_worker.die_with_parent).

Ray: ``ray.init(address)`` ("auto" finds a running cluster, "local" starts a one-machine
instance without the dashboard); usage statistics are off (RAY_USAGE_STATS_ENABLED=0: nothing
is sent anywhere); each task is a ``ray.remote`` call of run_task.
"""

import multiprocessing
import os
import threading
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Callable

RowCallback = Callable[[dict], None]
TaskFunction = Callable[[dict, dict, "float | None"], dict]  # (base, task, time limit [s]) -> row; module level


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
    from legsim.app.campaign.worker import run_task

    short = dict(task, overrides={**task["overrides"], "sim.duration_s": 0.6})
    run_task(base, short, None)


def _campaign_task():
    from legsim.app.campaign.worker import run_task

    return run_task


class LocalRunner:
    """A process pool kept open across batches (tuning asks for a few runs at a time); ``work``:
    the task function, ``work(base, task, time_limit_s) -> row`` (default: a campaign run)."""

    def __init__(self, base: dict, workers: int, time_limit_s: float | None, warm_task: dict | None,
                 work: TaskFunction | None = None):
        self.base, self.workers, self.time_limit_s, self.warm_task = base, workers, time_limit_s, warm_task
        self.work = work or _campaign_task()
        self.pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> "LocalRunner":
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        if self.warm_task is not None and context.get_start_method() == "fork":
            from legsim.sim.compile_watch import announce_compiling, watch_compiles

            with watch_compiles(on_first=announce_compiling):  # a cold cache: the warm-up compiles
                warm_up(self.base, self.warm_task)
        from legsim.app.campaign.worker import die_with_parent

        forks_from_main = threading.current_thread() is threading.main_thread()  # run() submits here too
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context, initializer=die_with_parent,
                                        initargs=(os.getpid(), forks_from_main))  # fmt: skip
        return self

    def run(self, tasks: list[dict], on_row: RowCallback, submitted: Callable[[], None] = lambda: None) -> None:
        """Run ``tasks``; ``submitted()`` once they are queued (the worker processes exist)."""
        pending = {self.pool.submit(self.work, self.base, task, self.time_limit_s) for task in tasks}
        submitted()
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                on_row(future.result())

    def __exit__(self, *exc) -> None:
        self.pool.shutdown(cancel_futures=True)


class RayRunner:
    """A connection to a Ray cluster kept open across batches."""

    def __init__(self, address: str, base: dict, time_limit_s: float | None, work: TaskFunction | None = None):
        self.address, self.base, self.time_limit_s = address, base, time_limit_s
        self.work = work or _campaign_task()
        self.connected_here = False

    def __enter__(self) -> "RayRunner":
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        import ray

        self.connected_here = not ray.is_initialized()
        if self.connected_here and self.address == "local":  # a one-machine Ray instance for this campaign
            ray.init(include_dashboard=False, logging_level="WARNING", log_to_driver=False)
        elif self.connected_here:
            ray.init(address=self.address, logging_level="WARNING", log_to_driver=False)
        self.remote = ray.remote(num_cpus=1, max_retries=0)(self.work)
        self.base_ref = ray.put(self.base)
        return self

    def run(self, tasks: list[dict], on_row: RowCallback, submitted: Callable[[], None] = lambda: None) -> None:
        import ray

        pending = [self.remote.remote(self.base_ref, task, self.time_limit_s) for task in tasks]
        submitted()
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                on_row(ray.get(ref))

    def __exit__(self, *exc) -> None:
        import ray

        if self.connected_here:
            ray.shutdown()


def runner(backend: Backend, base: dict, time_limit_s: float | None, warm_task: dict | None = None,
           work: TaskFunction | None = None):
    """The runner of ``backend``: a context manager whose ``run(tasks, on_row, submitted)`` runs a
    batch; ``work``: another task function than a campaign run's (a calibration's residual)."""
    if backend.ray is not None:
        return RayRunner(backend.ray, base, time_limit_s, work)
    return LocalRunner(base, backend.workers, time_limit_s, warm_task, work)
