"""Run report (acceptance 4 of issue 5): every plot the issue lists is written for the default run
and report.md references each; the replay's geometry reproduces the logged feet and the COM."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from legsim.app.output.geometry import run_geometry
from legsim.app.scenarios import load_config
from legsim.app.output.views import read_run
from legsim.core.layout import LEGS

# the list: 3D foot trajectories, COM and ZMP against the support polygon, joint tracking
# and error, torques and currents against their limits, foot forces with contact phases shaded,
# body attitude (+ the trunk's motion against the command)
EXPECTED_PLOTS = {"feet_3d", "support", "joints", "joint_error", "motors", "feet", "attitude", "trunk"}


@pytest.fixture(scope="module")
def default_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report")
    done = subprocess.run([sys.executable, "-m", "legsim", "run", "--duration", "1.0", "--out", str(out)],
                          cwd=out, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return Path(done.stdout.strip().splitlines()[-1])


def test_every_plot_written_and_referenced(default_run):
    plots = {p.stem for p in (default_run / "plots").glob("*.png")}
    assert plots == EXPECTED_PLOTS
    report = (default_run / "report.md").read_text(encoding="utf-8")
    referenced = set(re.findall(r"!\[[^\]]*\]\(plots/(\w+)\.png\)", report))
    assert referenced == EXPECTED_PLOTS
    summary = json.loads((default_run / "summary.json").read_text())
    assert f"| joint tracking RMSE | {summary['joint_rmse_rad']:.4f} | rad |" in report
    assert "(replay.html)" in report and (default_run / "replay.html").is_file()


def test_geometry_reproduces_logged_feet_and_com(default_run):
    """Each foot geom's centre, recomputed from the logged base pose and joint angles, is the
    logged foot position (the same point: the foot site); the COM is Σ m_b x_b / M, inside the
    trunk's box while standing."""
    columns, _ = read_run(default_run)
    cfg = load_config(str(default_run / "config.toml"), [], None, None)[1]
    geo = run_geometry(columns, cfg)
    names = [s.name for s in geo.poses.shapes]
    for leg_index, leg in enumerate(LEGS):
        recomputed = geo.poses.geom_pos_w[:, names.index(f"{leg}_foot")]
        np.testing.assert_allclose(recomputed, geo.foot_pos_w[:, leg_index], atol=1e-9)
    base = np.column_stack([columns[f"base_pos_w_{a}_m"] for a in "xyz"])
    half = np.asarray(cfg.robot.body_size) / 2
    assert np.all(np.abs(geo.poses.com_w[0] - base[0]) < half)
    assert geo.stable[0] and geo.margin_m[0] > 0.05  # standing on four feet, COM well inside
