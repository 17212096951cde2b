"""Acceptance 4 (fault campaign: survival per fault with Wilson 95 % intervals, worst fault named)
and 5 (tuning: a falling weak-PID scenario tuned into one that stands, best.toml reproduces)."""

import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from legsim.app.campaign.faults import FAULT_WINDOW, fault_lists, survival_table, wilson_interval
from legsim.core.config.fault_draws import SIZES
from legsim.app.campaign.tune import pareto_front, parse_objective, parse_param, scenario_values, trial_overrides
from legsim.app.scenarios import load_config
from legsim.core.config.faults import FAULT_KINDS
from legsim.core.errors import LegsimInputError
from legsim.sim.loop import run
from legsim.sim.metrics import WALL_CLOCK_FIELDS

Z95 = 1.959963984540054  # standard normal quantile at 0.975
WEAK_PID = """description = "Weak PID without feed-forward: the trunk sags below the 0.2 m fall height"
[control]
feedforward = "none"
[control.pid]
kp = 10.0
kd = 1.0
[fall]
min_height = 0.2
"""


def legsim(*args: str, cwd: Path) -> tuple[Path, str]:
    proc = subprocess.run([sys.executable, "-m", "legsim", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    return Path(proc.stdout.strip().splitlines()[-1]), proc.stderr


def wilson_closed_form(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """(p̂ + z²/2n ∓ z·sqrt(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n), p̂ = k/n."""
    p = k / n
    centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


@pytest.mark.parametrize("k, n", [(0, 50), (13, 50), (49, 50), (50, 50), (1, 3)])
def test_wilson_interval_matches_the_closed_form(k, n):
    assert wilson_interval(k, n) == pytest.approx(wilson_closed_form(k, n), abs=1e-12)


def test_every_fault_kind_is_drawn_valid_inside_the_window():
    """Every kind's random faults validate as a scenario (load_config) and start inside the window."""
    duration_s = 2.0
    faults = fault_lists(list(FAULT_KINDS), [0, 1, 2], duration_s, base_seed=0)
    assert [f[0]["kind"] for f in faults] == [k for k in FAULT_KINDS for _ in range(3)]
    for (fault,) in faults:
        assert FAULT_WINDOW[0] * duration_s - 1e-3 <= fault["at_s"] <= FAULT_WINDOW[1] * duration_s + 1e-3
        if SIZES[fault["kind"]][0] is not None:
            assert SIZES[fault["kind"]][0][0] <= fault["value"] <= SIZES[fault["kind"]][0][1]
    assert len({f[0]["direction_deg"] for f in faults if f[0]["kind"] == "push"}) == 3  # random directions


@pytest.fixture(scope="module")
def fault_campaign(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("faults")
    return legsim("campaign", "faults", "default", "--seeds", "50", "--kinds", "push,can_loss", "--duration", "0.5",
                  "--workers", "2", "--out", str(cwd), cwd=cwd)[0]


def test_fault_campaign_reports_survival_with_wilson_intervals(fault_campaign):
    """50 runs per kind; survival = runs that ended without falling; the report's rates and
    intervals are the closed-form Wilson interval of those counts; the worst fault is named."""
    rows = pq.read_table(fault_campaign / "results.parquet").to_pylist()
    assert len(rows) == 100 and {r["status"] for r in rows} <= {"ok", "fell"}
    assert {r["fault.kind"] for r in rows} == {"push", "can_loss"}
    pushes = [r for r in rows if r["fault.kind"] == "push"]
    assert len(pushes) == 50 and len({r["fault.direction_deg"] for r in pushes}) == 50
    table = {t["fault.kind"]: t for t in survival_table(rows)}
    report = (fault_campaign / "report.md").read_text()
    for kind in ("push", "can_loss"):
        survived = sum(r["status"] == "ok" for r in rows if r["fault.kind"] == kind)
        low, high = wilson_closed_form(survived, 50)
        assert table[kind]["survived"] == survived and table[kind]["runs"] == 50
        assert (table[kind]["ci_low"], table[kind]["ci_high"]) == pytest.approx((low, high), abs=1e-12)
        assert f"| {kind} | 50 | {survived} | {survived / 50:.1%} | {low:.1%} – {high:.1%} | 0 |" in report
    # a 40-200 N push of 0.1 s knocks the 12 kg trunk over in some runs; a lossy CAN bus does not here
    assert 0 < table["push"]["survived"] < table["can_loss"]["survived"]
    assert f"Worst fault: **push** (survival {table['push']['survived'] / 50:.0%}" in report
    assert (fault_campaign / "plots" / "survival.png").exists()
    fell = [r for r in pushes if r["status"] == "fell"]
    assert all(r["fell_at_s"] > r["fault.at_s"] for r in fell)  # they fell after the push, not before


def test_bad_fault_kind_and_objective_and_param():
    with pytest.raises(LegsimInputError, match="--kinds"):
        from legsim.app.campaign.faults import parse_kinds

        parse_kinds("push,meteor")
    with pytest.raises(LegsimInputError, match="unknown; choose one of"):
        parse_objective("happiness")
    with pytest.raises(LegsimInputError, match="LOW < HIGH"):
        parse_param("control.pid.kp=200:40")
    assert parse_objective("cot") == ("cost_of_transport", "minimize")
    assert parse_objective("distance_m") == ("distance_m", "maximize")


def test_a_per_kind_parameter_tunes_one_element_of_the_scenarios_gains():
    """KEY.knee sets the knee's element of a per-kind value; the other kinds keep the scenario's
    (here kp [80, 43, 54.8], kd [2, 1.75, 1.18]); a scalar value is spread to all three kinds
    first; trial 0 starts from the scenario's own elements."""
    base = {"control": {"pid": {"kp": [80.0, 43.0, 54.8], "kd": [2.0, 1.75, 1.18], "ki": 0.0}}}
    values = {"control.pid.kp.knee": 30.0, "control.pid.kd.hip": 1.0, "control.pid.ki.abad": 0.5, "gait.step_height": 0.05}
    assert trial_overrides(base, values, 0) == {"control.pid.kp": [80.0, 43.0, 30.0], "control.pid.kd": [2.0, 1.0, 1.18],
                                                "control.pid.ki": [0.5, 0.0, 0.0], "gait.step_height": 0.05}
    params = [parse_param("control.pid.kp.knee=20:100"), parse_param("control.pid.kd.hip=0.5:4:log")]
    assert scenario_values(base, params, 0) == {"control.pid.kp.knee": 54.8, "control.pid.kd.hip": 1.75}


def test_pareto_front_keeps_the_non_dominated_points():
    points = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (2.5, 3.0)]
    assert pareto_front(points) == [(1.0, 5.0), (2.0, 3.0), (4.0, 1.0)]


def test_tuning_turns_a_falling_scenario_into_a_standing_one(tmp_path):
    """The weak PID (kp = 10) lets the trunk sag under 0.2 m: trial 0 (the scenario as given) falls.
    40 TPE trials over kp and kd find a config that stands with a lower joint tracking RMSE;
    best.toml, run with ``legsim run``'s loader, reproduces the reported metrics exactly."""
    (tmp_path / "weak.toml").write_text(WEAK_PID)
    folder, stderr = legsim("tune", "weak.toml", "--param", "control.pid.kp=5:150", "--param", "control.pid.kd=0.2:5",
                            "--objective", "joint_rmse_rad", "--trials", "40", "--duration", "1.0", "--workers", "2",
                            "--out", str(tmp_path), cwd=tmp_path)
    rows = pq.read_table(folder / "results.parquet").to_pylist()
    assert len(rows) == 40 and [r["trial"] for r in rows] == list(range(40))
    first = rows[0]
    assert (first["control.pid.kp"], first["control.pid.kd"], first["status"]) == (10.0, 1.0, "fell")
    standing = [r for r in rows if r["status"] == "ok"]
    best = min(standing, key=lambda r: r["joint_rmse_rad"])
    assert best["joint_rmse_rad"] < first["joint_rmse_rad"]
    assert f"best: trial {best['trial']}, joint_rmse_rad = {best['joint_rmse_rad']:.6g}" in stderr
    text = (folder / "best.toml").read_text()
    assert tomllib.loads(text)["control"]["pid"]["kp"] == best["control.pid.kp"]
    _, cfg = load_config(str(folder / "best.toml"), [], None, None)
    summary = run(cfg, np.random.default_rng(cfg.sim.seed)).summary
    metrics = [k for k, v in summary.items() if isinstance(v, float) and k not in WALL_CLOCK_FIELDS]
    assert summary["status"] == "ok" and len(metrics) > 10
    assert all(summary[k] == best[k] for k in metrics)
    assert "| 0 (first) | 10 | 1 | fell |" in (folder / "report.md").read_text()
