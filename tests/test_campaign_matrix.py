"""The stress matrix (`legsim campaign matrix`: controllers × scenarios × faults × seeds, survival
per cell with Wilson 95 % intervals, the worst cell named) and the `stress` scenario's random
faults (seed 002 §5.3: deterministic per seed, different across seeds)."""

import csv
import math
import re
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from cli_runner import legsim_inline, legsim_process
from legsim.app.campaign.faults import FAULT_WINDOW
from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError
from legsim.core.config.fault_draws import SIZES
from legsim.sim.loop import run

Z95 = 1.959963984540054  # standard normal quantile at 0.975


def wilson_closed_form(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """(p̂ + z²/2n ∓ z·sqrt(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n), p̂ = k/n."""
    p = k / n
    centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


@pytest.fixture(scope="module")
def matrix(tmp_path_factory):
    """2 controllers × 1 scenario × 2 faults × 2 seeds of 1.5 s."""
    cwd = tmp_path_factory.mktemp("matrix")
    proc = legsim_process("campaign", "matrix", "--controllers", "pid,smc", "--scenarios", "default", "--faults",
                          "push,can_loss", "--seeds", "2", "--duration", "1.5", "--workers", "2", "--out", str(cwd),
                          cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_matrix_reports_every_cell_with_its_wilson_interval(matrix):
    """One cell per (controller, scenario, fault), each of 2 runs with the seeds 0 and 1; its rate
    is survived / runs and its interval the closed-form Wilson interval; each controller met the
    same two faults of each kind; the worst cell is printed and in the report."""
    folder = Path(matrix.stdout.strip().splitlines()[-1])
    rows = pq.read_table(folder / "results.parquet").to_pylist()
    assert len(rows) == 8 and {r["status"] for r in rows} <= {"ok", "fell"}
    cells = {(r["control.joint"], r["scenario"], r["fault.kind"]) for r in rows}
    assert cells == {(c, "default", f) for c in ("pid", "smc") for f in ("push", "can_loss")}
    for kind in ("push", "can_loss"):
        faults = {c: sorted((r["seed"], r["fault.at_s"], r["fault.value"], r["fault.direction_deg"]) for r in rows
                            if r["control.joint"] == c and r["fault.kind"] == kind) for c in ("pid", "smc")}
        assert faults["pid"] == faults["smc"] and [f[0] for f in faults["pid"]] == [0, 1]
        assert all(FAULT_WINDOW[0] * 1.5 - 1e-3 <= f[1] <= FAULT_WINDOW[1] * 1.5 + 1e-3 for f in faults["pid"])
    with open(folder / "cells.csv", newline="", encoding="utf-8") as source:
        table = list(csv.DictReader(source))
    assert len(table) == 4
    report = (folder / "report.md").read_text()
    for cell in table:
        group = [r for r in rows if (r["control.joint"], r["scenario"], r["fault.kind"])
                 == (cell["controller"], cell["scenario"], cell["fault"])]
        survived = sum(r["status"] == "ok" for r in group)
        low, high = wilson_closed_form(survived, 2)
        assert (int(cell["runs"]), int(cell["survived"]), int(cell["failed"])) == (2, survived, 0)
        assert float(cell["survival"]) == survived / 2
        assert (float(cell["ci_low"]), float(cell["ci_high"])) == pytest.approx((low, high), abs=1e-12)
        assert (f"| {cell['controller']} | default | {cell['fault']} | 2 | {survived} | {survived / 2:.1%} | "
                f"{low:.1%} – {high:.1%} | 0 |") in report
    rates = [(float(c["survival"]), float(c["ci_high"])) for c in table]
    assert rates == sorted(rates)  # worst first
    worst = table[0]
    if float(worst["survival"]) < 1.0:
        name = f"{worst['controller']} × default × {worst['fault']}"
        assert f"Worst cell: **{name}**" in report and f"Worst cell: {name}" in matrix.stdout
    assert (folder / "plots" / "survival_matrix.png").stat().st_size > 0


@pytest.mark.parametrize("args, message", [
    (["--controllers", "pid,pdq"], "unknown controller 'pdq'"),
    (["--controllers", ","], "--controllers"),
    (["--scenarios", "default,moon"], "unknown scenario 'moon'"),
    (["--scenarios", ""], "--scenarios"),
    (["--scenarios", "default,default"], "default listed twice"),
    (["--faults", "push,meteor"], "--faults 'push,meteor'"),
    (["--faults", ""], "--faults"),
    (["--seeds", "0"], "--seeds"),
])
def test_matrix_bad_input_is_one_line_and_exit_2(args, message, tmp_path, capsys):
    code, out, err = legsim_inline(["campaign", "matrix", *args, "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("legsim: error: ") and message in err
    assert not (tmp_path / "out").exists()


def stress_faults(seed: int, duration_s: float | None = None) -> list[dict]:
    _, cfg = load_config("stress", [], seed, duration_s)
    return [f.model_dump() for f in cfg.scheduled_faults()]


def test_stress_faults_are_deterministic_per_seed_and_differ_across_seeds():
    """The stress scenario's random faults: the same list for the same seed, another for another;
    one per 5 s slot of 5-170 s (33), each starting in its slot's first half and over before the
    next slot; kinds, targets and sizes within their ranges; then seed 002 §5.3's three faults."""
    first, again, other = stress_faults(0), stress_faults(0), stress_faults(1)
    assert first == again and first != other
    for faults in (first, other):
        drawn, final = faults[:-3], faults[-3:]
        assert [(f["kind"], f["at_s"]) for f in final] == [("can_loss", 170.0), ("imu_failure", 170.0),
                                                           ("leg_failure", 170.0)]
        assert len(drawn) == 33
        for i, f in enumerate(drawn):
            slot_start = 5.0 + 5.0 * i
            assert slot_start <= f["at_s"] <= slot_start + 2.5
            assert f["at_s"] + f["duration_s"] <= slot_start + 5.0
            assert f["kind"] in ("push", "imu_failure", "can_loss")
            value_range = SIZES[f["kind"]][0]
            if value_range is not None:
                assert value_range[0] <= f["value"] <= value_range[1]
            if f["kind"] == "push":
                assert 40.0 <= f["force_N"] <= 100.0 and f["duration_s"] == 0.1
            if f["kind"] == "can_loss":
                assert 0.5 <= f["duration_s"] <= 2.0
        assert len({f["kind"] for f in drawn}) == 3
    # a shorter run keeps the slots that fit: the first two of the same draw
    assert stress_faults(0, 15.0)[:-3] == first[:2]


def test_random_faults_leave_the_run_generator_and_fault_campaigns_alone():
    """faults_random draws from its own stream: the run's Generator is untouched (same noise);
    a fault campaign's injected fault replaces the random ones as it replaces the scenario's."""
    from legsim.app.campaign.spec import resolve
    from legsim.app.scenarios import read_scenario

    _, raw = read_scenario("stress")
    cfg = resolve(raw, {"overrides": {}, "seed": 3, "faults": [{"kind": "push", "at_s": 1.0, "force_N": 50.0,
                                                                "duration_s": 0.1}]})
    assert [f.kind for f in cfg.scheduled_faults()] == ["push"]


@pytest.mark.parametrize("override, message", [
    ("faults_random.per_minute=60", "leaves 0.5 s per fault, less than the longest fault (2 s)"),
    ("faults_random.kinds=[]", "faults_random.kinds"),
    ('faults_random.kinds=["push","push"]', "faults_random.kinds"),
    ('faults_random.kinds=["meteor"]', "faults_random.kinds"),
    ("faults_random.hold_s=[2.0,0.5]", "faults_random.hold_s"),
    ("faults_random.end_s=4.0", "must be after start_s"),
])
def test_bad_faults_random_table_is_an_input_error(override, message):
    with pytest.raises(LegsimInputError, match=re.escape(message)):
        load_config("stress", [override], None, None)


def test_random_faults_act_in_the_run_and_leave_its_noise_alone():
    """A run with one random push (window 1-3 s, one 2 s slot) lists it among its faults, started
    when drawn; its noisy IMU readings up to the push are those of the run without it, bit for bit
    (the draws have their own stream of the seed); after it the trunk moves differently."""
    sets = ["faults_random.per_minute=30", 'faults_random.kinds=["push"]', "faults_random.start_s=1.0",
            "faults_random.push_force_N=[80.0,80.0]"]
    _, cfg = load_config("default", sets, 0, 3.0)
    _, plain = load_config("default", [], 0, 3.0)
    (push,) = cfg.scheduled_faults()
    with_push, without = (run(c, np.random.default_rng(0)) for c in (cfg, plain))
    (entry,) = with_push.summary["faults"]
    assert (entry["kind"], entry["at_s"], entry["force_N"]) == ("push", push.at_s, 80.0)
    assert push.at_s <= entry["started_s"] < push.at_s + cfg.sim.control_dt
    pushed = with_push.columns
    n = len(pushed["time_s"])  # up to its end or its fall
    plain_cols = {k: v[:n] for k, v in without.columns.items()}
    before, after = pushed["time_s"] < push.at_s, pushed["time_s"] > push.at_s + 0.1
    gyro, speed = "imu_gyro_b_x_radps", "base_vel_w_y_mps"
    assert before.sum() > 100 and np.array_equal(pushed[gyro][before], plain_cols[gyro][before])
    assert np.max(np.abs(pushed[speed][after] - plain_cols[speed][after])) > 0.05
