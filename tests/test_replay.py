"""The offline 3D replay (acceptance 1 of issue 5): replay.html opened from a file:// URL in
headless Chromium (Debian's, driven by Playwright) makes no network request, draws the scene, the
slider moves the robot, the stability indicator agrees with the run's data where the COM
projection is inside the support polygon and where it is outside (a standing robot pushed over),
and the drawn foot-force arrows and joint-power colours agree with the time series' row.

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
from legsim.physics.model.build import build_quadruped_spec
from legsim.physics.terrain.surfaces import make_terrain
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


RED, BLUE = "rgb(220,40,30)", "rgb(40,90,220)"  # the page's colours: joint power > 0 (consuming), < 0
BAR_RED, BAR_BLUE = "rgb(220, 50, 40)", "rgb(40, 90, 220)"  # the side bars' (as the browser writes styles)
ARROW_M_PER_WEIGHT = 0.3  # [m] docs/run-folder.md's arrow length of a force equal to the robot's weight
CLEAR_FORCE_N = 5.0  # [N] frames tested have each foot in contact pushing harder than this
CLEAR_POWER_W = 0.5  # [W] joint powers this far from 0 have a sign the test checks


def logged_rows(run: Path) -> dict[str, np.ndarray]:
    log = pq.read_table(run / "timeseries.parquet")
    return {name: log.column(name).to_numpy() for name in log.column_names}


def foot_data(col: dict[str, np.ndarray], row: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(feet (4, 3) [m], foot forces in the world (4, 3) [N], in contact (4,) bool) at ``row``."""
    feet = np.array([[col[f"{leg}_foot_pos_w_{a}_m"][row] for a in "xyz"] for leg in LEGS])
    forces = np.array([[col[f"{leg}_foot_force_w_{a}_N"][row] for a in "xyz"] for leg in LEGS])
    return feet, forces, np.array([col[f"{leg}_contact"][row] > 0 for leg in LEGS])


def clear_frame(col, row: int, feet_down: int | None) -> bool:
    """Whether ``row`` is one the test can judge: the feet in contact push > CLEAR_FORCE_N, the
    others carry nothing, and (``feet_down``) that many are down, else (None) some are up, some
    down and the joint powers have both signs."""
    _, forces, contact = foot_data(col, row)
    magnitude = np.linalg.norm(forces, axis=1)
    if not (np.all(magnitude[contact] > CLEAR_FORCE_N) and np.all(magnitude[~contact] == 0)):
        return False
    if feet_down is not None:
        return contact.sum() == feet_down
    power = np.array([col[f"{j}_tau_Nm"][row] * col[f"{j}_qd_radps"][row] for j in JOINT_NAMES])
    return 0 < contact.sum() < 4 and (power > CLEAR_POWER_W).any() and (power < -CLEAR_POWER_W).any()


SCENE_TRACES = """() => { const d = document.getElementById('view3d').data;
  return {ax: d[2].x, ay: d[2].y, az: d[2].z, colour: d[4].marker.color, text: d[4].text,
          bars: Array.from(document.querySelectorAll('#power .bar')).map(b => b.style.background)}; }"""


def test_force_arrows_and_power_colours_match_the_data(page, tipped_run):
    """At a frame with four feet down and at one with some lifted: an arrow from each foot in
    contact, tip − foot = (0.3 m / m g)·F (length ∝ force, along it), none from a lifted foot;
    each joint's dot (and bar) red where τ·q̇ > 0, blue where < 0, labelled with τ·q̇ [W]."""
    col = logged_rows(tipped_run)
    cfg = load_config(str(tipped_run / "config.toml"), [], None, None)[1]
    model = build_quadruped_spec(describe_quadruped(cfg.robot), cfg.sim.physics_dt, make_terrain(cfg.terrain)).compile()
    m_per_N = ARROW_M_PER_WEIGHT / (model.body_mass.sum() * -model.opt.gravity[2])
    frame_times = np.array(page.evaluate("window.legsimReplay.frame_times_s"))
    rows = np.searchsorted(col["time_s"], col["time_s"][0] + frame_times - 1e-9)
    signs = set()
    for feet_down in (4, None):
        frame = next(n for n, r in enumerate(rows) if clear_frame(col, r, feet_down))
        set_slider(page, frame_times[frame])
        drawn = page.evaluate(SCENE_TRACES)
        feet, forces, contact = foot_data(col, rows[frame])
        arrows = np.array([drawn[a] for a in ("ax", "ay", "az")], dtype=float).T.reshape(-1, 3, 3)  # start, tip, gap
        assert len(arrows) == contact.sum() and np.isnan(arrows[:, 2]).all()
        np.testing.assert_allclose(arrows[:, 0], feet[contact], atol=1e-4)
        np.testing.assert_allclose(arrows[:, 1] - arrows[:, 0], m_per_N * forces[contact], atol=2e-4)
        power = np.array([col[f"{j}_tau_Nm"][rows[frame]] * col[f"{j}_qd_radps"][rows[frame]] for j in JOINT_NAMES])
        clear = np.abs(power) > CLEAR_POWER_W
        colours, labels, bars = drawn["colour"][-12:], drawn["text"][-12:], drawn["bars"]
        assert [c for c, ok in zip(colours, clear) if ok] == [RED if p > 0 else BLUE for p in power[clear]]
        assert [b for b, ok in zip(bars, clear) if ok] == [BAR_RED if p > 0 else BAR_BLUE for p in power[clear]]
        assert [float(label.split()[-2]) for label in labels] == pytest.approx(power, abs=0.051)
        signs |= set(np.sign(power[clear]))
    assert signs == {-1.0, 1.0}


def test_replay_command_rebuilds_and_prints_path(tipped_run, tmp_path):
    page_file = tipped_run / "replay.html"
    page_file.unlink()
    done = legsim_process("replay", str(tipped_run), cwd=tmp_path)  # no display here: prints the path only
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == str(page_file)
    assert page_file.stat().st_size < 15e6
    bad = legsim_process("replay", str(tmp_path), cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "not a run folder" in bad.stderr
