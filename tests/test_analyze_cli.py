"""``legsim analyze joint``: one JSON object with the margins and step metrics, an analysis folder
with analysis.json, bode.png and step.png whose path is the last line; bad input exits 2 with one
line and writes nothing."""

import io
import json
import re
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
from cli_runner import legsim_inline

from legsim.app.cli import main as cli
from legsim.app.scenarios import load_config
from legsim.core.layout import QUADRUPED

REQUIRED_KEYS = {
    "gain_margin_db", "phase_margin_deg", "crossover_hz", "rise_time_s", "settling_time_s", "overshoot_pct",
    "parameters", "controller", "joint", "inertia_kgm2",
}  # fmt: skip
FOLDER = re.compile(r"^analyze-joint-(?P<controller>\w+)-\d{8}T\d{6}Z(-\d+)?$")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


legsim = legsim_inline


@pytest.fixture(scope="module")
def pid_json_run(tmp_path_factory):
    """(exit code, stdout, stderr, out folder) of ``legsim analyze joint --controller pid --joint hip
    --json``, run once for the module (capsys is per test, so the streams are redirected here)."""
    out = tmp_path_factory.mktemp("analyze")
    stdout, stderr = io.StringIO(), io.StringIO()
    with redirect_stdout(stdout), redirect_stderr(stderr), pytest.raises(SystemExit) as exit_info:
        cli.main(["analyze", "joint", "--controller", "pid", "--joint", "hip", "--json", "--out", str(out)])
    return exit_info.value.code, stdout.getvalue(), stderr.getvalue(), out


def test_json_is_one_object_with_the_required_keys(pid_json_run):
    code, stdout, _, _ = pid_json_run
    assert code == 0
    report = json.loads(stdout)  # the whole of stdout is one JSON object
    assert REQUIRED_KEYS <= report.keys()
    assert report["controller"] == "pid" and report["joint"] == "FL_hip"
    assert 0.0 < report["phase_margin_deg"] < 90.0 and report["crossover_hz"] > 0.0
    configured_kp = QUADRUPED.per_kind(load_config("default", [], None, None)[1].control.pid.kp)
    assert report["parameters"]["kp"] == pytest.approx(configured_kp.tolist())


def test_folder_holds_the_three_files_and_is_the_last_line(pid_json_run):
    _, stdout, stderr, out = pid_json_run
    folder = Path(stderr.strip().splitlines()[-1])  # with --json the path goes to stderr
    assert folder.parent == out and FOLDER.match(folder.name).group("controller") == "pid"
    assert sorted(p.name for p in folder.iterdir()) == ["analysis.json", "bode.png", "step.png"]
    assert json.loads((folder / "analysis.json").read_text()) == json.loads(stdout)
    for name in ("bode.png", "step.png"):
        assert (folder / name).read_bytes()[:8] == PNG_MAGIC
    assert [p.name for p in out.iterdir()] == [folder.name]  # no temporary folder left behind


def test_table_mode_prints_the_table_the_json_and_the_path_last(tmp_path, capsys):
    code, stdout, _ = legsim(["analyze", "joint", "--controller", "fopid", "--tune-pm", "65", "--out", str(tmp_path)],
                             capsys)
    assert code == 0
    lines = stdout.strip().splitlines()
    assert Path(lines[-1]).parent == tmp_path and FOLDER.match(Path(lines[-1]).name)
    assert "phase margin" in stdout and "pid (same bandwidth)" in stdout
    report = json.loads(stdout[stdout.index("\n{") + 1 : stdout.rindex("}") + 1])
    assert report["fopid"]["phase_margin_deg"] == pytest.approx(65.0, abs=1e-6)
    assert {"kp", "kd", "mu", "lam", "ki"} <= report["tuning"].keys()


BAD_INPUTS = [
    ("unknown-controller", ["--controller", "lqr"], ["lqr", "pid", "fopid"]),
    ("unknown-joint", ["--joint", "elbow"], ["elbow", "abad", "hip", "knee"]),
    ("pm-too-large", ["--controller", "fopid", "--tune-pm", "95"], ["--tune-pm", "95", "(0, 90)"]),
    ("pm-zero", ["--controller", "fopid", "--tune-pm", "0"], ["--tune-pm", "(0, 90)"]),
    ("pm-not-a-number", ["--controller", "fopid", "--tune-pm", "high"], ["--tune-pm", "high", "number"]),
    ("tune-not-fopid", ["--controller", "pid", "--tune-pm", "65"], ["--tune-pm", "fopid"]),
    ("step-not-a-number", ["--step", "big"], ["--step", "big"]),
    ("step-zero", ["--step", "0"], ["--step", "non-zero"]),
    ("delay-not-whole", ["--delay-steps", "1.5"], ["--delay-steps", "whole number"]),
    ("delay-negative", ["--delay-steps", "-1"], ["--delay-steps", "-1"]),
    ("no-linear-model", ["--controller", "task_smc"], ["task_smc", "no linear model", "supported", "pid"]),
    ("bad-set", ["--set", "control.pid.kp=-1"], ["control.pid.kp"]),
    ("not-joint", [], ["leg"]),
]


@pytest.mark.parametrize("args, expected", [c[1:] for c in BAD_INPUTS], ids=[c[0] for c in BAD_INPUTS])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(args, expected, tmp_path, capsys):
    out = tmp_path / "out"
    what = ["leg"] if args == [] else ["joint"]
    code, stdout, stderr = legsim(["analyze", *what, *args, "--out", str(out)], capsys)
    assert code == 2
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("legsim: error: "), stderr
    for fragment in expected:
        assert fragment in lines[0]
    assert stdout == ""
    assert not out.exists()
