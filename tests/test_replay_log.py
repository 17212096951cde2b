"""Replaying a robot log on the twin (legsim replay-log, app/simreal/replay.py) on a bench rig
(robot.fixed_base): the rig's welded trunk, a replay of the twin's own log that reproduces it,
the comparison files of the run folder, the time offset of a shifted log, and the excitation
signals of ``legsim excite`` (analysis/excitation.py)."""

import json

import numpy as np
import pytest
from cli_runner import legsim_inline

from legsim.analysis.excitation import FADE_S, RANGE_MARGIN, TORQUE_SHARE, safe_amplitude, unit_signal
from legsim.app.scenarios import load_config
from legsim.app.simreal.compare import compare
from legsim.app.simreal.log import load_log
from legsim.app.simreal.replay import replay_log
from legsim.core.layout import QUADRUPED
from legsim.sim.loop import run

BENCH = ["--set", "robot.fixed_base=true", "--set", "sensors.encoder.enabled=false"]


@pytest.fixture(scope="module")
def bench_log(tmp_path_factory):
    """A 1.5 s chirp on the FL leg of the bench rig, replayed on the twin: (folder, robot log path)."""
    folder = tmp_path_factory.mktemp("bench")
    csv = folder / "chirp.csv"
    from legsim.app.cli import main as cli

    for argv in (["excite", "--joint", "FL", "--duration", "1.5", "--f1", "3", "--out", str(csv), *BENCH],
                 ["replay-log", str(csv), "--out", str(folder / "runs"), *BENCH, "--set", "sim.log_dt=0.001"]):
        with pytest.raises(SystemExit) as done:
            cli.main(argv)
        assert done.value.code == 0
    (run_folder,) = (folder / "runs").iterdir()
    return folder, run_folder


def test_fixed_base_holds_the_trunk_in_the_air():
    """A welded trunk stays where the builder puts it (0.5 m up, level) and the legs, 0.4 m long
    at most, never reach the ground: no foot force."""
    _, cfg = load_config("stand", ["robot.fixed_base=true"], 0, 0.3)
    outcome = run(cfg, np.random.default_rng(0))
    c = outcome.columns
    assert outcome.status == "ok"
    np.testing.assert_allclose(c["base_pos_w_z_m"], 0.5)
    np.testing.assert_allclose(c["base_roll_rad"], 0.0, atol=1e-12)
    assert max(np.max(c[f"{leg}_foot_force_n_N"]) for leg in QUADRUPED.legs) == 0.0


def test_replay_folder_has_the_comparison(bench_log):
    _, run_folder = bench_log
    assert (run_folder / "status").read_text().strip() == "ok"
    for name in ("config.toml", "timeseries.parquet", "comparison.md", "comparison.json",
                 "plots/overlay_joints.png"):
        assert (run_folder / name).exists(), name
    gap = json.loads((run_folder / "comparison.json").read_text())
    assert gap["joint_rmse_rad"] < 0.01  # the twin tracks the chirp (the CSV's q is its reference)
    assert gap["offset_s"] > 0  # and lags it: a tracking loop behind its reference


def test_replay_of_own_log_reproduces_it_and_finds_a_7ms_shift(bench_log):
    """The twin replaying its own log (same config, same seed) gives back its joint angles; the
    same log with its measured angles 7 ms late is found 7 ms late (within 1 ms)."""
    _, run_folder = bench_log
    _, cfg = load_config("default", ["robot.fixed_base=true", "sensors.encoder.enabled=false"], None, None)
    log = load_log(run_folder / "timeseries.parquet", QUADRUPED, cfg.sim.control_dt)
    _, cfg = load_config("default", ["robot.fixed_base=true", "sensors.encoder.enabled=false"], None, log.duration_s)
    columns = replay_log(cfg, log, "reference").columns
    gap = compare(columns, log, QUADRUPED)
    assert gap.joint_rmse_rad < 2e-4  # [rad] vs the chirp's 0.3 rad amplitude
    assert abs(gap.offset_s) < 5e-4
    late = log.shifted(0.007)
    late.columns = {n: (late.columns[n] if n.endswith("_q_rad") else log.columns[n]) for n in log.columns}
    shifted_gap = compare(columns, late, QUADRUPED)
    assert shifted_gap.offset_s == pytest.approx(-0.007, abs=0.001)  # the simulation leads the late log by 7 ms


def test_torque_drive_needs_torques(tmp_path, capsys, bench_log):
    folder, _ = bench_log
    code, _, err = legsim_inline(["replay-log", str(folder / "chirp.csv"), "--drive", "torque", "--out",
                                  str(tmp_path / "o"), *BENCH], capsys)  # fmt: skip
    assert code == 2 and "--drive torque needs every joint's tau_cmd_Nm or tau_Nm" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("kind", ["chirp", "multisine", "prbs"])
def test_excitation_signals_start_and_end_at_rest_within_unit_amplitude(kind):
    t = np.arange(0.0, 10.0 + 1e-9, 0.001)
    x = unit_signal(kind, t, 0.2, 4.0)
    assert np.max(np.abs(x)) <= 1.0 + 1e-12
    assert x[0] == pytest.approx(0.0, abs=1e-12) and x[-1] == pytest.approx(0.0, abs=1e-12)  # the fades
    assert np.max(np.abs(x[(t > FADE_S) & (t < 10 - FADE_S)])) > 0.9  # it does excite


def test_chirp_sweeps_its_band():
    """A logarithmic chirp from f0 to f1 over T: f(t) = f0 (f1/f0)^(t/T); zero crossings counted in
    the last second give about f(T - 0.5 s) · 2 crossings per second."""
    t = np.arange(0.0, 10.0, 0.0005)
    x = unit_signal("chirp", t, 0.2, 4.0)
    last = x[(t > 8.5) & (t < 9.5)]
    crossings = np.count_nonzero(np.diff(np.sign(last)) != 0)
    assert crossings == pytest.approx(2 * 0.2 * 20 ** (9.0 / 10.0), rel=0.1)


def test_safe_amplitude_keeps_range_and_torque():
    # range: centre 0.0 in [-0.4, 1.0] -> room 0.4 - margin
    assert safe_amplitude(1.0, 0.0, -0.4, 1.0, 1e-6, 30.0, 1.0) == pytest.approx(0.4 - RANGE_MARGIN)
    # torque: J (2π f)² A = share · τ_max -> A = 0.5 · 10 / (0.01 · (2π·5)²)
    bound = TORQUE_SHARE * 10.0 / (0.01 * (2 * np.pi * 5.0) ** 2)
    assert safe_amplitude(1.0, 0.0, -3.0, 3.0, 0.01, 10.0, 5.0) == pytest.approx(bound)
    assert safe_amplitude(0.01, 0.0, -3.0, 3.0, 0.01, 10.0, 5.0) == pytest.approx(0.01)
