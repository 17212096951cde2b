"""What a process killed by SIGKILL leaves behind (issue 14, part 5), with real child processes:
- ``legsim run`` killed while it fills its run folder leaves a hidden temporary folder; the next
  publish into the same folder removes it, and never one whose owner is alive (a reused pid, a
  process that started later under the same pid, counts as dead);
- ``legsim sweep`` killed while its pool workers simulate: the workers die with it (they ran on,
  alone, for the rest of their task).
Processes are looked at through /proc (Linux)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from legsim.app.output.processes import host_hash, start_ticks
from legsim.app.output.rundir import TEMPORARY, publish

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
WORKERS_GONE_S = 5.0  # [s] the pool workers must be gone this soon after their driver is killed


def _legsim(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "legsim", *args], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)  # fmt: skip


def _wait_for(condition, timeout_s: float, what: str, every_s: float = 0.005):
    """Poll ``condition()`` until it returns something truthy (returned) or fail after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        found = condition()
        if found:
            return found
        time.sleep(every_s)
    pytest.fail(f"timed out after {timeout_s:g} s waiting for {what}")


def _kill(process: subprocess.Popen) -> None:
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie does not: it has exited and only waits to be reaped)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] not in "ZX"


def _temporaries(out: Path) -> list[Path]:
    return [p for p in out.glob(".*.tmp") if p.is_dir()]


def test_killed_run_leaves_a_temporary_folder_that_the_next_run_removes(tmp_path):
    out = tmp_path / "runs"
    run = _legsim("run", "--duration", "0.3", "--out", str(out), cwd=tmp_path)
    stale = _wait_for(lambda: _temporaries(out) if out.is_dir() else [], 300, "the run's temporary folder")
    _kill(run)
    assert [p for p in stale if p.exists()] and not [p for p in out.iterdir() if not p.name.startswith(".")]
    assert int(TEMPORARY.match(stale[0].name)["pid"]) == run.pid

    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        pid, start, host = sleeper.pid, start_ticks(sleeper.pid), host_hash()
        other_host = "f" * 8 if host != "f" * 8 else "0" * 8
        kept = {
            "alive": out / f".default-x.{pid}-{start}-{host}-0123abcd.tmp",
            "alive, older format": out / f".default-x.{pid}-0123abcd.tmp",
            "another host's": out / f".default-x.{run.pid}-{start}-{other_host}-0123abcd.tmp",
            "not legsim's": out / ".notes.tmp",
        }
        removed = {
            "killed": stale[0],
            "reused pid": out / f".default-x.{pid}-{start + 1}-{host}-0123abcd.tmp",
            "dead, older format": out / f".default-x.{run.pid}-0123abcd.tmp",
        }
        for folder in [*kept.values(), *removed.values()]:
            folder.mkdir(exist_ok=True)
            (folder / "config.toml").write_text("")
        published = publish(out, "next", lambda tmp: (tmp / "status").write_text("ok\n"))
        assert {name: path.exists() for name, path in kept.items()} == dict.fromkeys(kept, True)
        assert {name: path.exists() for name, path in removed.items()} == dict.fromkeys(removed, False)
        assert published.is_dir()
    finally:
        _kill(sleeper)


def _children(pid: int) -> list[int]:
    """The pids whose parent is ``pid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        if int(text[text.rindex(")") + 2:].split()[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _workers(driver: int) -> list[int]:
    """The driver's pool workers: its forked children, which run the driver's own command line."""
    try:
        command = Path(f"/proc/{driver}/cmdline").read_bytes()
    except OSError:
        return []
    workers = []
    for pid in _children(driver):
        try:
            if Path(f"/proc/{pid}/cmdline").read_bytes() == command:
                workers.append(pid)
        except OSError:
            pass
    return workers


def _steady_workers(driver: int, n_workers: int) -> list[int] | None:
    """The driver's ``n_workers`` workers once the same ones are there a second apart (a child
    forked to exec another program shows the driver's command line for a moment too)."""
    found = sorted(_workers(driver))
    if len(found) != n_workers:
        return None
    time.sleep(1.0)  # and the workers have started their tasks
    return found if sorted(_workers(driver)) == found else None


def _kill_driver_then_expect_its_workers_gone(driver: subprocess.Popen, n_workers: int, startup_s: float) -> None:
    """Once ``driver`` has ``n_workers`` pool workers (within ``startup_s``), SIGKILL it: its
    workers must be gone within WORKERS_GONE_S (any left are killed here, so a failed test leaves
    no orphan running)."""
    workers: list[int] = []
    try:
        workers = _wait_for(lambda: _steady_workers(driver.pid, n_workers), startup_s, f"{n_workers} pool worker(s)",
                            every_s=0.05)  # fmt: skip
        assert all(_alive(pid) for pid in workers)
    finally:
        _kill(driver)
    try:
        _wait_for(lambda: not any(_alive(pid) for pid in workers), WORKERS_GONE_S, "the workers to exit", every_s=0.05)
    finally:
        for pid in filter(_alive, workers):
            os.kill(pid, signal.SIGKILL)


def test_sweep_workers_die_with_their_killed_driver(tmp_path):
    driver = _legsim("sweep", "--grid", "control.pid.kp=60,80", "--workers", "2", "--duration", "20",
                     "--out", str(tmp_path), cwd=tmp_path)  # fmt: skip
    _kill_driver_then_expect_its_workers_gone(driver, 2, 300)


# a driver whose worker is told to watch its parent pid only (no parent-death signal): the
# watchdog alone, as on platforms without prctl
WATCHDOG_DRIVER = """
import multiprocessing, os, time
from concurrent.futures import ProcessPoolExecutor
from legsim.app.campaign.worker import die_with_parent
pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"), initializer=die_with_parent,
                           initargs=(os.getpid(), False))
pool.submit(time.sleep, 60)
time.sleep(60)
"""


def test_the_watchdog_alone_ends_an_orphaned_worker(tmp_path):
    _kill_driver_then_expect_its_workers_gone(subprocess.Popen([sys.executable, "-c", WATCHDOG_DRIVER], cwd=tmp_path),
                                              1, 120)  # fmt: skip
