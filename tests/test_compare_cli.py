"""``legsim compare``: the same scenario and seed with several controllers, one folder with the
table as Markdown and CSV, overlay plots and each controller's run folder."""

import csv
import re

import pytest

from legsim.app.cli import main as cli
from legsim.app.output.tracked_joints import tracked_joints
from legsim.app.studies.compare import COLUMNS, parse_controllers
from legsim.core.errors import LegsimInputError
from legsim.core.layout import BIPED, QUADRUPED

SHORT = "1.5"  # [s]: long enough (calibration 0.5 s, ramp 1 s) to cover the 0.05 m the cost of transport needs


def call(argv: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exit_info:
        cli.main(argv)
    out, err = capsys.readouterr()
    return exit_info.value.code, out, err


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    """pid and smc on the default scenario for 1 s; returns (exit code, [folders written])."""
    out_dir = tmp_path_factory.mktemp("compare")
    try:
        cli.main(["compare", "--controllers", "pid,smc", "--duration", SHORT, "--seed", "3", "--out", str(out_dir)])
    except SystemExit as done:
        code = done.code
    folders = [p for p in out_dir.iterdir() if not p.name.startswith(".")]
    return code, folders


def test_compare_writes_one_complete_folder(comparison):
    code, folders = comparison
    assert code == 0
    assert len(folders) == 1 and re.match(r"^compare-default-\d{8}T\d{6}Z$", folders[0].name)
    folder = folders[0]
    for name in ("comparison.md", "comparison.csv", "plots/motion.png", "plots/joints.png"):
        assert (folder / name).stat().st_size > 0, name
    for controller in ("pid", "smc"):
        for name in ("config.toml", "summary.json", "timeseries.parquet", "status"):
            assert (folder / controller / name).exists(), f"{controller}/{name}"


def test_compare_table_has_a_row_per_controller_with_every_metric(comparison):
    _, folders = comparison
    rows = list(csv.DictReader((folders[0] / "comparison.csv").open()))
    assert [r["controller"] for r in rows] == ["pid", "smc"]
    for row in rows:
        assert row["status"] == "ok"
        for _, key, *_ in COLUMNS[1:]:
            assert row[key] != "" and float(row[key]) == float(row[key]), key  # present, not NaN
    markdown = (folders[0] / "comparison.md").read_text()
    assert "| pid |" in markdown and "| smc |" in markdown and "seed 3" in markdown


def test_compare_runs_each_controller_on_the_same_seed_and_scenario(comparison):
    _, folders = comparison
    configs = {c: (folders[0] / c / "config.toml").read_text() for c in ("pid", "smc")}
    for text in configs.values():
        assert "seed = 3" in text
    assert 'joint = "pid"' in configs["pid"] and 'joint = "smc"' in configs["smc"]


@pytest.mark.parametrize(
    "controllers, expected",
    [("pid,lqr", "unknown controller 'lqr'"), ("pid,pid", "pid listed twice"), (",", "comma-separated")],
)
def test_bad_controller_lists_are_one_line_errors(controllers, expected, capsys, tmp_path):
    code, out, err = call(["compare", "--controllers", controllers, "--out", str(tmp_path)], capsys)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and expected in err
    assert not list(tmp_path.iterdir())


def test_bad_set_is_reported_before_anything_runs(capsys, tmp_path):
    code, _, err = call(["compare", "--controllers", "pid,smc", "--set", "control.smc.lam=-1", "--out", str(tmp_path)], capsys)
    assert code == 2 and "control.smc.lam" in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_parse_controllers_lists_the_allowed_names():
    with pytest.raises(LegsimInputError, match="allowed: pid, smc, task_smc, adrc, fopid, hybrid"):
        parse_controllers("pd")


def test_biped_comparison_has_the_overlays_of_its_own_joints(tmp_path, capsys):
    """The overlays are drawn for every robot: the biped's joints.png follows its first leg's hip
    pitch and knee (app/output/tracked_joints.py), as the quadruped's FL_hip and FL_knee."""
    assert tracked_joints(BIPED) == ("L_hip_pitch", "L_knee") and tracked_joints(QUADRUPED) == ("FL_hip", "FL_knee")
    code, _, err = call(["compare", "biped", "--controllers", "pid,fopid", "--duration", "0.5", "--out", str(tmp_path)],
                        capsys)  # fmt: skip
    assert code == 0, err
    folder = next(p for p in tmp_path.iterdir() if not p.name.startswith("."))
    for name in ("plots/motion.png", "plots/joints.png", "pid/replay.html", "fopid/report.md"):
        assert (folder / name).stat().st_size > 0, name
