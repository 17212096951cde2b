"""The offline 3D replay (acceptance 1 of issue 5): replay.html opened from a file:// URL in
headless Chromium (Debian's, driven by Playwright) makes no network request, draws the scene, the
slider moves the robot, and the stability indicator agrees with the run's data where the COM
projection is inside the support polygon and where it is outside (a standing robot pushed over).

The expected stability is recomputed here independently of legsim's geometry code: COM
= Σ m_b x_b / Σ m_b over MuJoCo's bodies at the logged pose, support polygon by scipy's Qhull and
matplotlib's point-in-polygon test."""

import io
from pathlib import Path

import mujoco
import numpy as np
import pyarrow.parquet as pq
import pytest
from cli_runner import legsim_process
from matplotlib.path import Path as PolygonPath
from PIL import Image
from scipy.spatial import ConvexHull

from legsim.app.scenarios import load_config
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.build import build_quadruped_spec
from legsim.physics.terrain import make_terrain
from legsim.robots.quadruped import describe_quadruped

CHROMIUM = "/usr/bin/chromium"  # Debian's chromium (.ci/run installs it); Playwright drives it
CLEAR_MARGIN_M = 0.05  # [m] frames tested are this far inside / outside the support polygon
# a standing robot (all feet down) pushed sideways hard enough to tip over, fall check off
TIP_OVER = [
    "stand", "--duration", "1.2", "--set", "fall.enabled=false",
    "--set", 'faults=[{at_s=0.5, kind="push", force_N=300.0, direction_deg=90.0, duration_s=0.3}]',
]  # fmt: skip


@pytest.fixture(scope="module")
def tipped_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("replay")
    done = legsim_process("run", *TIP_OVER, "--out", str(out), cwd=out)
    assert done.returncode == 0, done.stderr
    return Path(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def page(tipped_run):
    """The replay page loaded in headless Chromium; page.requests: every URL the page asked for."""
    playwright = pytest.importorskip("playwright.sync_api")
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM)
        tab = browser.new_page(viewport={"width": 1280, "height": 760})
        tab.requests = []
        tab.on("request", lambda request: tab.requests.append(request.url))
        tab.goto((tipped_run / "replay.html").resolve().as_uri())
        tab.wait_for_function("window.legsimReplay && window.legsimReplay.ready", timeout=60_000)
        print(f"replay ready {tab.evaluate('window.legsimReplay.timing.ready_ms'):.0f} ms after navigation")
        yield tab
        browser.close()


def expected_stability(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """(time [s], signed margin [m] of the COM projection: > 0 inside the support polygon of the
    feet in contact, < 0 outside, −inf without 3 feet down) at every logged row."""
    cfg = load_config(str(run / "config.toml"), [], None, None)[1]
    model = build_quadruped_spec(describe_quadruped(cfg.robot), cfg.sim.physics_dt, make_terrain(cfg.terrain)).compile()
    data = mujoco.MjData(model)
    log = pq.read_table(run / "timeseries.parquet")
    col = {name: log.column(name).to_numpy() for name in log.column_names}
    joints = model.jnt_qposadr[[model.joint(j).id for j in JOINT_NAMES]]
    margins = []
    for i in range(len(col["time_s"])):
        data.qpos[:3] = [col[f"base_pos_w_{a}_m"][i] for a in "xyz"]
        data.qpos[3:7] = [col[f"base_quat_q{c}"][i] for c in "wxyz"]
        data.qpos[joints] = [col[f"{j}_q_rad"][i] for j in JOINT_NAMES]
        mujoco.mj_kinematics(model, data)
        com = model.body_mass @ data.xipos / model.body_mass.sum()
        feet = np.array([[col[f"{leg}_foot_pos_w_{a}_m"][i] for a in "xy"] for leg in LEGS
                         if col[f"{leg}_contact"][i] > 0])  # fmt: skip
        if len(feet) < 3:
            margins.append(-np.inf)
            continue
        hull = feet[ConvexHull(feet).vertices]
        edges = [abs(cross_2d(b - a, com[:2] - a)) / np.linalg.norm(b - a) for a, b in zip(hull, np.roll(hull, -1, 0))]
        inside = PolygonPath(hull).contains_point(com[:2])
        margins.append(min(edges) if inside else -min(edges))
    return col["time_s"], np.array(margins)


def cross_2d(u: np.ndarray, v: np.ndarray) -> float:
    """z of u × v for plane vectors: |u × v| / |u| is v's distance from the line along u."""
    return float(u[0] * v[1] - u[1] * v[0])


def set_slider(page, t: float) -> None:
    """Move the time slider to t [s] as a user would (input event), wait until it is painted."""
    page.eval_on_selector("#slider", "(s, t) => { s.value = String(t); s.dispatchEvent(new Event('input')); }", t)
    page.evaluate("window.legsimReplay.drawn()")


def scene_pixels(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.locator("#view3d").screenshot())).convert("RGB"), dtype=float)


def test_no_network_and_scene_drawn(page, tipped_run):
    assert set(page.requests) == {(tipped_run / "replay.html").resolve().as_uri()}
    pixels = scene_pixels(page)
    colours = np.unique(pixels.reshape(-1, 3), axis=0)
    assert len(colours) > 50 and pixels.std() > 10.0  # a drawn scene, not a blank canvas
    api = page.evaluate("({d: window.legsimReplay.duration_s, t: window.legsimReplay.time_s})")
    assert api == {"d": pytest.approx(1.2, abs=1e-6), "t": 0}


def test_slider_moves_robot_and_stability_matches_data(page, tipped_run):
    t, margin = expected_stability(tipped_run)
    frame_times = np.array(page.evaluate("window.legsimReplay.frame_times_s"))
    rows = np.searchsorted(t, frame_times - 1e-9)
    inside = [ft for ft, r in zip(frame_times, rows) if margin[r] > CLEAR_MARGIN_M]
    outside = [ft for ft, r in zip(frame_times, rows) if margin[r] < -CLEAR_MARGIN_M]
    assert inside and outside, "the scenario must have the COM clearly inside and clearly outside"
    page.uncheck("#follow")  # a fixed camera: only the robot and its overlays move
    set_slider(page, inside[0])
    assert page.get_attribute("#stability", "data-stable") == "true"
    assert page.evaluate("window.legsimReplay.time_s") == pytest.approx(inside[0])
    standing = scene_pixels(page)
    set_slider(page, outside[0])
    assert page.get_attribute("#stability", "data-stable") == "false"
    tipping = scene_pixels(page)
    changed = np.any(np.abs(standing - tipping) > 30, axis=-1).mean()
    assert changed > 0.002  # the drawn robot moved (fraction of the scene's pixels)
    page.evaluate(f"window.legsimReplay.setTime({inside[-1]})")
    page.evaluate("window.legsimReplay.drawn()")
    assert page.get_attribute("#stability", "data-stable") == "true"


def test_replay_command_rebuilds_and_prints_path(tipped_run, tmp_path):
    page_file = tipped_run / "replay.html"
    page_file.unlink()
    done = legsim_process("replay", str(tipped_run), cwd=tmp_path)  # no display here: prints the path only
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == str(page_file)
    assert page_file.stat().st_size < 15e6
    bad = legsim_process("replay", str(tmp_path), cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "not a run folder" in bad.stderr
