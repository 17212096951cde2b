"""``legsim sweep``: the grid and Monte Carlo specs, bad specs (one line, exit 2, no run), a
2×3×2-seed grid (acceptance 1), the per-run time limit, and resume after SIGKILL (acceptance 2)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from legsim.app.campaign import store
from legsim.app.cli import main as cli
from legsim.app.campaign.spec import (
    base_table,
    config_hash,
    make_tasks,
    parse_dist,
    parse_grid,
    resolve,
    sample,
    sweep_overrides,
)
from legsim.app.campaign.worker import run_task
from legsim.app.scenarios import load_config, read_scenario
from legsim.core.errors import LegsimInputError
from legsim.sim.loop import run
from legsim.sim.metrics import WALL_CLOCK_FIELDS

SHORT_S = "0.2"  # [s] simulated time of each test run
VOLATILE = {*WALL_CLOCK_FIELDS, "run_wall_s", "worker_pid"}  # wall-clock columns: differ between any two runs


def legsim(*args: str, cwd: Path, **kwargs):
    return subprocess.run([sys.executable, "-m", "legsim", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, **kwargs)


def results(folder: Path) -> list[dict]:
    """results.parquet rows without the wall-clock columns."""
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in pq.read_table(folder / "results.parquet").to_pylist()]


def campaign_folder(proc: subprocess.CompletedProcess) -> Path:
    assert proc.returncode == 0, proc.stderr
    return Path(proc.stdout.strip().splitlines()[-1])


def test_grid_range_includes_stop_and_keeps_whole_numbers():
    assert parse_grid("control.pid.kp=60:140:20") == ("control.pid.kp", [60, 80, 100, 120, 140])
    assert parse_grid("terrain.slope_deg=0.1:0.3:0.1") == ("terrain.slope_deg", [0.1, 0.2, 0.3])
    assert parse_grid('control.joint="pid","smc"') == ("control.joint", ["pid", "smc"])


def test_monte_carlo_samples_follow_their_distribution():
    """uniform(0.6, 1.4): mean (a+b)/2 = 1.0 and variance (b-a)²/12; 4000 samples put the sample
    mean within 4 standard errors sqrt(var/n) of it; every sample inside [a, b]."""
    key, name, args = parse_dist("contact.mu_static=uniform(0.6,1.4)")
    draws = np.array([sample(name, args, np.random.default_rng(7 + i)) for i in range(4000)])
    var = (1.4 - 0.6) ** 2 / 12
    assert key == "contact.mu_static" and draws.min() >= 0.6 and draws.max() <= 1.4
    assert abs(draws.mean() - 1.0) < 4 * np.sqrt(var / len(draws))
    assert abs(draws.var() - var) < 0.1 * var
    points = sweep_overrides(["control.pid.kp=60,80"], ["contact.mu_static=uniform(0.6,1.4)"], 3, sample_seed=1)
    assert [p["control.pid.kp"] for p in points] == [60, 60, 60, 80, 80, 80]
    assert points == sweep_overrides(["control.pid.kp=60,80"], ["contact.mu_static=uniform(0.6,1.4)"], 3, 1)


def test_a_quoted_colon_is_a_string_value_not_a_range():
    assert parse_grid('robot.source="builtin:small","builtin:large"') == (
        "robot.source", ["builtin:small", "builtin:large"])
    assert parse_grid("control.pid.kp=60:100:20") == ("control.pid.kp", [60, 80, 100])


@pytest.mark.parametrize("option, bad", [
    ("control.pid.kp=140:60:20", "empty range"), ("control.pid.kp=60:140:0", "empty range"),
    ("control.pid.kp=60:140", "three finite numbers"), ("control.pid.kp=", "dotted.key=VALUES"),
    ("control.pid.kp=1,1", "repeated"),
])
def test_bad_grid_axes(option, bad):
    with pytest.raises(LegsimInputError, match=bad):
        parse_grid(option)


@pytest.mark.parametrize("option, bad", [
    ("contact.mu_static=uniform(1.4,0.6)", "low < high"), ("contact.mu_static=gauss(1,2)", "NAME one of"),
    ("contact.mu_static=normal(1,-1)", "std > 0"), ("contact.mu_static=loguniform(0,1)", "low > 0"),
])
def test_bad_distributions(option, bad):
    with pytest.raises(LegsimInputError, match=bad):
        parse_dist(option)


@pytest.mark.parametrize("args, words", [
    (["--grid", "control.pid.kpp=60:140:20"], ["control.pid.kpp", "did you mean control.pid.kp"]),
    (["--grid", "control.pid.kp=140:60:20"], ["empty range"]),
    (["--random", "4", "--dist", "contact.mu_static=uniform(2,1)"], ["uniform", "low < high"]),
    (["--dist", "contact.mu_static=uniform(1,2)"], ["--random"]),
    (["--grid", "contact.mu_static=-1,1"], ["run 0", "contact.mu_static", ">= 0"]),
    (["--workers", "0"], ["--workers", "whole number in 1 .."]),
    (["--resume", "nowhere"], ["--resume 'nowhere'", "not a campaign folder: no spec.json"]),
    (["--resume", "nowhere", "--grid", "control.pid.kp=1,2"], ["--resume DIR", "no other spec options"]),
    (["--robot", "hexapod", "--grid", "control.pid.kp=60,80"], ["robot.source 'hexapod'"]),
    (["--robot", "builtin:hexapod", "--grid", "control.pid.kp=60,80"], ["unknown built-in robot", "builtin:small"]),
])
def test_bad_spec_is_one_line_exit_2_before_any_run(tmp_path, capsys, args, words):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["sweep", *args, "--out", str(tmp_path / "runs")])
    assert exit_info.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("legsim: error:") and all(w in lines[0] for w in words), lines
    assert not (tmp_path / "runs").exists()


@pytest.fixture(scope="module")
def grid_runs(tmp_path_factory):
    """The 2×3×2-seed grid run twice: with 2 workers and with 1."""
    cwd = tmp_path_factory.mktemp("grid")
    args = ["sweep", "default", "--grid", "terrain.slope_deg=0,4", "--grid", "control.pid.kp=60:140:40",
            "--seeds", "2", "--duration", SHORT_S, "--out", str(cwd / "runs")]
    return [campaign_folder(legsim(*args, "--workers", n, cwd=cwd)) for n in ("2", "1")]


def test_grid_gives_one_row_per_point_and_seed(grid_runs):
    """12 rows: the product of slope {0, 4} × kp {60, 100, 140} × seeds {0, 1}, each the run that
    ``legsim run`` with the same --set values gives (same config hash, same metrics)."""
    rows = results(grid_runs[0])
    assert len(rows) == 12 and [r["run"] for r in rows] == list(range(12))
    points = sorted((r["terrain.slope_deg"], r["control.pid.kp"], r["seed"]) for r in rows)
    assert points == sorted((s, kp, seed) for s in (0, 4) for kp in (60, 100, 140) for seed in (0, 1))
    assert all(r["status"] == "ok" and r["sim_time_s"] == pytest.approx(float(SHORT_S)) for r in rows)
    row = rows[7]
    _, cfg = load_config("default", [f"terrain.slope_deg={row['terrain.slope_deg']}",
                                     f"control.pid.kp={row['control.pid.kp']}"], row["seed"], float(SHORT_S))
    assert row["config_hash"] == config_hash(cfg)
    summary = run(cfg, np.random.default_rng(cfg.sim.seed)).summary
    assert all(row[k] == summary[k] for k in ("distance_m", "energy_J", "joint_rmse_rad", "roll_max_deg"))
    # the grid keys really reach the runs: a stiffer PID tracks the joints better on the same slope
    rmse = {(r["terrain.slope_deg"], r["control.pid.kp"]): r["joint_rmse_rad"] for r in rows if r["seed"] == 0}
    assert rmse[(0, 60)] > rmse[(0, 100)] > rmse[(0, 140)]


def test_grid_twice_and_with_one_worker_is_identical(grid_runs):
    """The second run of the grid, on one worker instead of two, stores the same rows: the runs
    are deterministic and independent of which worker ran them, and in which order."""
    two_workers, one_worker = (results(f) for f in grid_runs)
    assert two_workers == one_worker
    report = (grid_runs[0] / "report.md").read_text()
    assert "12 of 12 runs stored: 12 ok" in report and (grid_runs[0] / "plots" / "control.pid.kp.png").exists()
    assert (grid_runs[0] / "errors.txt").read_text() == ""


def test_run_over_its_time_limit_is_failed_with_its_error_line(tmp_path):
    """A 2 s run with a 0.01 s wall-clock limit stops at the first progress check after it:
    status error, the limit in its error line and in errors.txt; the next run still runs."""
    _, raw = read_scenario("default")
    base = base_table(raw, [], 2.0)
    tasks = make_tasks(base, [{"control.pid.kp": 60}], [0, 1])
    folder = store.create(tmp_path, "sweep-default", {"tasks": tasks})
    for task, limit in zip(tasks, (0.01, None)):
        store.write_row(folder, run_task(base, dict(task, overrides={"sim.duration_s": 0.2} if limit is None
                                                    else task["overrides"]), limit))
    rows = store.compact(folder)
    assert rows[0]["status"] == "error" and "exceeded the 0.01 s time limit" in rows[0]["error"]
    assert rows[0]["sim_time_s"] < 2.0 and rows[1]["status"] == "ok"
    errors = (folder / "errors.txt").read_text().splitlines()
    assert len(errors) == 1 and errors[0].startswith(f"run 0 ({tasks[0]['config_hash']}) error:")


def test_resume_after_sigkill_runs_each_missing_run_once(tmp_path):
    """Kill the sweep (its whole process group) with SIGKILL after a few runs are stored;
    --resume runs only the others: every run stored once, the stored ones untouched."""
    n_runs = 12
    args = ["sweep", "default", "--grid", "control.pid.kp=40:150:10", "--duration", SHORT_S, "--workers", "1",
            "--out", str(tmp_path / "runs")]
    proc = subprocess.Popen([sys.executable, "-m", "legsim", *args], cwd=tmp_path, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    parts = _wait_for_parts(tmp_path / "runs", at_least=3, proc=proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    folder = parts.parent
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in parts.glob("*.parquet")}
    assert 3 <= len(before) < n_runs, "killed too late to test resuming"
    assert not (folder / "results.parquet").exists()

    resumed = legsim("sweep", "--resume", str(folder), "--workers", "1", cwd=tmp_path)
    assert campaign_folder(resumed) == folder
    assert f"{len(before)} of {n_runs} runs already stored, {n_runs - len(before)} to run" in resumed.stderr
    rows = results(folder)
    assert sorted(r["run"] for r in rows) == list(range(n_runs))
    assert len({r["config_hash"] for r in rows}) == n_runs
    assert [r["control.pid.kp"] for r in rows] == list(range(40, 160, 10))
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in parts.glob("*.parquet")}
    assert all(after[name] == stamp for name, stamp in before.items())  # not re-run, not re-written
    assert not list(parts.glob(".*.tmp"))


def _wait_for_parts(out: Path, at_least: int, proc: subprocess.Popen) -> Path:
    """The campaign's parts/ folder once it holds ``at_least`` stored runs."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        found = list(out.glob("sweep-default-*/parts"))
        if found and len(list(found[0].glob("*.parquet"))) >= at_least:
            return found[0]
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.02)
    raise AssertionError("the sweep stored no runs in time")


def test_each_run_gets_the_defaults_its_robot_brings():
    """A sweep over robot.source resolves each run like `legsim run --robot`: the zoo pack's
    tables under the scenario (defaults <- robot <- scenario <- --set <- the run's overrides)."""
    _, raw = read_scenario("default")
    base = base_table(raw, ["control.pid.kd=0.3"], 1.0)
    points = [{"robot.source": f"builtin:{name}"} for name in ("small", "large")]
    for task in make_tasks(base, points, [0]):
        name = task["overrides"]["robot.source"].removeprefix("builtin:")
        _, expected = load_config("default", [f"robot.source=\"builtin:{name}\"", "control.pid.kd=0.3"], 0, 1.0)
        assert resolve(base, task) == expected
        assert resolve(base, task).control.pid.kd == 0.3
