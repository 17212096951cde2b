"""One campaign run, the function both backends call: task -> result row.

A worker process (a pool process or a Ray worker) keeps one :class:`ModelCache` for its life, so
the MuJoCo model of a robot/terrain is compiled once per worker, not once per run. A run that
raises, diverges or passes its time limit gives a row with status ``error`` / ``diverged`` and
its error line; the row never raises.
"""

import ctypes
import os
import signal
import sys
import threading
import time

import numpy as np

from legsim.app.campaign.spec import resolve
from legsim.core.errors import error_line
from legsim.physics.model.cache import ModelCache
from legsim.sim.loop import run

MODELS = ModelCache()  # this process's compiled models
FAILED = ("error", "diverged")
PR_SET_PDEATHSIG = 1  # prctl(2) option: the signal this process gets when its parent dies
PARENT_POLL_S = 0.5  # [s] the watchdog's interval between looks at the parent pid


class RunTimeLimit(Exception):
    """The run took longer than the campaign's per-run wall-clock limit."""


def run_task(base: dict, task: dict, time_limit_s: float | None) -> dict:
    """The result row of one task (campaign_spec): run, config_hash, seed, the overrides by
    their dotted keys, fault columns (fault campaigns), status, error line (or None), every
    scalar summary metric, run_wall_s (the wall time this row took, setup included) [s] and
    worker_pid (the process that ran it)."""
    started = time.perf_counter()
    row = {"run": task["index"], "config_hash": task["config_hash"], "seed": task["seed"], **task["overrides"]}
    row |= fault_columns(task.get("faults"))
    try:
        cfg = resolve(base, task)
        outcome = run(cfg, np.random.default_rng(cfg.sim.seed), _deadline(time_limit_s), models=MODELS)
        summary = outcome.summary
        row |= {"status": outcome.status, "error": outcome.message if outcome.status in FAILED else None}
        row |= {k: v for k, v in summary.items() if _scalar(v) and k not in row and k != "error"}
    except Exception as err:  # noqa: BLE001 - a campaign records a crashed run and goes on
        row |= {"status": "error", "error": error_line(err)}
    row["run_wall_s"] = time.perf_counter() - started
    row["worker_pid"] = os.getpid()
    return row


def die_with_parent(parent_pid: int, death_signal: bool) -> None:
    """Pool initializer: end this worker as soon as the driver ``parent_pid`` dies, even by
    SIGKILL (nothing else would: an orphaned worker runs its task to the end and then idles).
    ``death_signal``: ask Linux for SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG; only
    when the driver forks its workers from its main thread: the signal follows the forking
    thread); a daemon thread also checks the parent pid every PARENT_POLL_S (every platform)."""
    if death_signal and sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl in this libc: the watchdog alone
            pass
    if os.getppid() != parent_pid:  # the driver died before the signal was set
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="legsim-parent-watchdog", daemon=True).start()


def _watch_parent(parent_pid: int) -> None:
    """Exit the process once it has been orphaned (re-parented away from ``parent_pid``)."""
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def fault_columns(faults: list[dict] | None) -> dict:
    """fault.kind, fault.target, fault.at_s ... of a fault campaign's single injected fault."""
    if not faults:
        return {}
    fault = faults[0]
    target = fault.get("joint") or fault.get("leg")
    return {"fault.kind": fault["kind"], "fault.target": target, "fault.at_s": fault["at_s"],
            "fault.duration_s": fault.get("duration_s"), "fault.value": fault.get("value"),
            "fault.force_N": fault.get("force_N"), "fault.direction_deg": fault.get("direction_deg")}


def _deadline(time_limit_s: float | None):
    """A progress callback that raises RunTimeLimit once the run has taken ``time_limit_s``;
    the loop records the exception as status ``error`` with this message."""
    if time_limit_s is None:
        return None
    end = time.perf_counter() + time_limit_s

    def check(sim_time_s: float) -> None:
        if time.perf_counter() > end:
            raise RunTimeLimit(f"run exceeded the {time_limit_s:g} s time limit at t = {sim_time_s:.2f} s")

    return check


def _scalar(value) -> bool:
    return value is None or isinstance(value, (bool, int, float, str))
