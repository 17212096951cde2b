"""Robot log import (app/simreal/log.py): legsim's own names, a CSV under a column map (renamed
columns, degrees, milliseconds, a flipped sign), a ROS 2 MCAP bag written with rosbags, irregular
timestamps resampled to the control rate, gaps reported; and bad logs, case by case: one line,
exit 2, nothing written."""

from pathlib import Path

import numpy as np
import pyarrow.csv as pa_csv
import pytest
from cli_runner import legsim_inline
from log_files import FLIPPED, JOINTS, write_bag, write_mapped_csv, write_parquet

from legsim.app.simreal.log import MAX_NAN_RUN_S, load_log
from legsim.core.errors import LegsimInputError
from legsim.core.layout import QUADRUPED

CONTROL_DT = 0.001  # [s]
FREQ_HZ = np.linspace(0.5, 2.0, len(JOINTS))  # each joint's sine


def signals(time_s: np.ndarray) -> dict[str, np.ndarray]:
    """q_j = 0.3 sin(2π f_j t) + 0.1 j, the reference 0.01 rad ahead, τ_cmd = 2 cos(2π f_j t) and a
    slow trunk roll: closed forms to compare the imported values with."""
    columns = {"time_s": time_s, "base_roll_rad": 0.02 * np.sin(time_s), "base_pitch_rad": 0.0 * time_s,
               "base_yaw_rad": 0.0 * time_s}  # fmt: skip
    for j, (joint, f) in enumerate(zip(JOINTS, FREQ_HZ)):
        columns[f"{joint}_q_rad"] = 0.3 * np.sin(2 * np.pi * f * time_s) + 0.1 * j
        columns[f"{joint}_qref_rad"] = columns[f"{joint}_q_rad"] + 0.01
        columns[f"{joint}_tau_cmd_Nm"] = 2.0 * np.cos(2 * np.pi * f * time_s)
    return columns


def expected_q(time_s: np.ndarray) -> np.ndarray:
    return np.column_stack([0.3 * np.sin(2 * np.pi * f * time_s) + 0.1 * j for j, f in enumerate(FREQ_HZ)])


@pytest.fixture
def log_200hz():
    return signals(np.arange(0.0, 1.0 + 1e-9, 0.005))


def test_legsim_names_need_no_map(tmp_path, log_200hz):
    log = load_log(write_parquet(tmp_path / "t.parquet", log_200hz), QUADRUPED, CONTROL_DT)
    assert log.file_rate_hz == pytest.approx(200.0)
    assert len(log.time_s) == 1001 and log.time_s[1] == pytest.approx(CONTROL_DT)  # resampled to 1 kHz
    # linear interpolation of a sine sampled every h: error <= A (2π f h)² / 8 = 0.3 (2π 2 0.005)²/8 = 3.7e-4 rad
    assert np.max(np.abs(log.joint_matrix(QUADRUPED, "q_rad") - expected_q(log.time_s))) < 3.8e-4
    assert log.gaps == [] and log.nan_filled == {}


def test_column_map_units_sign_and_irregular_time(tmp_path, log_200hz):
    rng = np.random.default_rng(1)
    time_s = np.sort(rng.uniform(0.0, 1.0, 400))  # irregular samples ...
    time_s = np.concatenate(([0.0], time_s[(time_s < 0.4) | (time_s > 0.5)], [1.0]))  # ... with a 0.1 s hole
    csv, cmap = write_mapped_csv(tmp_path, signals(time_s))
    log = load_log(csv, QUADRUPED, CONTROL_DT, cmap)
    flipped = JOINTS.index(FLIPPED)
    raw = pa_csv.read_csv(csv).column(f"motor{flipped}_q_deg").to_numpy()
    assert np.sign(raw[1:20]).tolist() == (-np.sign(expected_q(time_s[1:20])[:, flipped])).tolist()  # the file's flip
    q, want = log.joint_matrix(QUADRUPED, "q_rad"), expected_q(log.time_s)
    outside_hole = (log.time_s < 0.39) | (log.time_s > 0.51)
    assert np.max(np.abs(q - want)[outside_hole]) < 0.02  # degrees -> rad, ms -> s, the flip undone
    assert log.file_rate_hz == pytest.approx(1.0 / np.median(np.diff(time_s)))
    assert any(a < 0.41 and b > 0.49 for a, b in log.gaps)  # the hole is reported


def test_bag_gives_the_parquet_values(tmp_path, log_200hz):
    bag_map = write_bag(tmp_path / "robot_bag", log_200hz)
    from_bag = load_log(tmp_path / "robot_bag", QUADRUPED, CONTROL_DT, bag_map)
    from_parquet = load_log(write_parquet(tmp_path / "t.parquet", log_200hz), QUADRUPED, CONTROL_DT)
    for signal in ("q_rad", "tau_cmd_Nm", "qref_rad"):
        np.testing.assert_allclose(from_bag.joint_matrix(QUADRUPED, signal),
                                   from_parquet.joint_matrix(QUADRUPED, signal), atol=1e-9)  # fmt: skip


def test_short_nan_runs_are_bridged(tmp_path, log_200hz):
    log_200hz["FL_knee_q_rad"][10:13] = np.nan  # 20 ms between known samples: below MAX_NAN_RUN_S
    log = load_log(write_parquet(tmp_path / "t.parquet", log_200hz), QUADRUPED, CONTROL_DT)
    assert log.nan_filled == {"FL_knee_q_rad": 3}
    assert np.isfinite(log.columns["FL_knee_q_rad"]).all()


def _drop(columns, name):
    return {k: v for k, v in columns.items() if k != name}


def _set(columns, name, rows, value):
    out = {k: v.copy() for k, v in columns.items()}
    out[name][rows] = value
    return out


MAP_DEG_ON_TORQUE = '[log.columns]\nFL_abad_tau_cmd_Nm = { source = "FL_abad_tau_cmd_Nm", unit = "deg" }\n'
NAN_RUN = slice(5, 5 + int(MAX_NAN_RUN_S / 0.005) + 2)

# (case, how the file is made: (tmp folder, columns) -> (path, map or None), what the line says)
BAD_LOGS = [
    ("no such file", lambda d, c: (d / "none.parquet", None), "no such file"),
    ("unknown format", lambda d, c: (_text(d / "log.xlsx", "x"), None), "unknown log format"),
    ("garbage parquet", lambda d, c: (_text(d / "log.parquet", "not parquet"), None), "not a readable parquet"),
    ("empty csv", lambda d, c: (_text(d / "log.csv", "time_s,FL_abad_q_rad\n"), None), "no rows"),
    ("no time column", lambda d, c: (write_parquet(d / "l.parquet", _drop(c, "time_s")), None), "no time column"),
    ("missing joint", lambda d, c: (write_parquet(d / "l.parquet", _drop(c, "RR_knee_q_rad")), None),
     "missing the joint angle column RR_knee_q_rad"),
    ("time backwards", lambda d, c: (write_parquet(d / "l.parquet", _set(c, "time_s", 50, 0.1)), None),
     "time is not increasing at row"),
    ("NaN time", lambda d, c: (write_parquet(d / "l.parquet", _set(c, "time_s", 7, np.nan)), None),
     "time column has missing"),
    ("NaN run", lambda d, c: (write_parquet(d / "l.parquet", _set(c, "FL_hip_q_rad", NAN_RUN, np.nan)), None),
     "FL_hip_q_rad is missing for"),
    ("two rows", lambda d, c: (write_parquet(d / "l.parquet", {k: v[:2] for k, v in c.items()}), None), "2 rows"),
    ("unit mismatch", lambda d, c: (write_parquet(d / "l.parquet", c), _text(d / "m.toml", MAP_DEG_ON_TORQUE)),
     "has unit 'deg', but FL_abad_tau_cmd_Nm is in Nm"),
    ("map source absent", lambda d, c: (write_parquet(d / "l.parquet", c),
                                        _text(d / "m.toml", '[log.columns]\nFL_hip_q_rad = "hip0"\n')),
     "no column 'hip0'"),
    ("map unknown name", lambda d, c: (write_parquet(d / "l.parquet", c),
                                       _text(d / "m.toml", '[log.columns]\nFL_hip_angle = "x"\n')),
     "FL_hip_angle is not a legsim column"),
    ("map bad sign", lambda d, c: (write_parquet(d / "l.parquet", c),
                                   _text(d / "m.toml", '[log.columns]\nFL_hip_q_rad = { source = "FL_hip_q_rad", sign = 2 }\n')),
     "sign = 2; allowed: 1 or -1"),
    ("map malformed", lambda d, c: (write_parquet(d / "l.parquet", c), _text(d / "m.toml", "[log\n")), "malformed TOML"),
    ("text in a joint column", lambda d, c: (_text(d / "log.csv", "time_s,FL_abad_q_rad\n0,a\n1,b\n2,c\n"), None),
     "missing the joint angle column"),
    ("garbage bag", lambda d, c: (_text(d / "log.mcap", "not mcap"), None), "not a readable bag"),
]


def _text(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("case, make, says", BAD_LOGS, ids=[c[0] for c in BAD_LOGS])
def test_bad_log_one_line_exit_2_nothing_written(case, make, says, tmp_path, capsys, log_200hz):
    folder = tmp_path / "in"
    folder.mkdir()
    path, cmap = make(folder, log_200hz)
    with pytest.raises(LegsimInputError, match=None):
        load_log(path, QUADRUPED, CONTROL_DT, cmap)
    out = tmp_path / "out"
    for command in (["log", "inspect", str(path)], ["replay-log", str(path), "--out", str(out)]):
        code, stdout, stderr = legsim_inline([*command, *(["--columns", str(cmap)] if cmap else [])], capsys)
        assert code == 2 and stdout == "", (command, stderr)
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(("legsim: error: log", "legsim: error: column map")), lines
        assert says in lines[0], lines[0]
    assert not out.exists()  # nothing written


BAD_CALIBRATIONS = [
    (["--params", "motor.resistanse"], "--params motor.resistanse: not a config key"),
    (["--params", "robot.source"], "--params robot.source: not a number"),
    (["--params", "motor.resistance=2:1"], "need LO < HI"),
    (["--params", "motor.resistance=a:b"], "expected KEY=LO:HI"),
    (["--params", "actuator.friction.coulomb_torque=0.1:0.5"], "the upper bounds together are not a valid config"),
    (["--params", "motor.resistance", "--fit", "q_rad,speed"], "--fit 'q_rad,speed': allowed"),
    (["--params", "motor.resistance", "--fit", "voltage_V"], "not every log holds voltage_V"),
    (["--params", "motor.resistance", "--drive", "torque"], "--drive torque needs"),
]


@pytest.mark.parametrize("args, says", BAD_CALIBRATIONS, ids=[c[1][:30] for c in BAD_CALIBRATIONS])
def test_bad_calibration_arguments_one_line_exit_2(args, says, tmp_path, capsys, log_200hz):
    log_200hz = {k: v for k, v in log_200hz.items() if "tau" not in k}
    path = write_parquet(tmp_path / "t.parquet", log_200hz)
    out = tmp_path / "cal"
    code, stdout, stderr = legsim_inline(["calibrate", str(path), *args, "--out", str(out)], capsys)
    assert code == 2 and stdout == "" and len(stderr.strip().splitlines()) == 1, stderr
    assert says in stderr, stderr
    assert not out.exists()
