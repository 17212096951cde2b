"""The offline 3D replay (acceptance 1 of issue 5; for the biped, issue 15): replay.html opened from
a file:// URL in headless Chromium (Debian's, driven by Playwright) makes no network request, draws
the scene, the slider moves the robot, the stability indicator agrees with the run's data where
the judged point is inside the support polygon and where it is not, the drawn support polygon
and ZMP are the run's, and the drawn foot-force arrows and joint-power colours agree with the
time series' row. Every test runs on two runs: a standing quadruped pushed over (the indicator
judges the COM projection against the hull of the feet in contact) and a walking biped pushed
sideways (it judges the measured ZMP against the hull of the loaded soles' corners).

The expected geometry is recomputed here independently of legsim's geometry code: COM
= Σ m_b x_b / Σ m_b over MuJoCo's bodies at the logged pose, the soles' corners as MuJoCo's sites
at the logged pose, support polygon by scipy's Qhull and matplotlib's point-in-polygon test."""

import io
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pyarrow.parquet as pq
import pytest
from cli_runner import legsim_process
from matplotlib.path import Path as PolygonPath
from PIL import Image
from scipy.spatial import ConvexHull, QhullError

from legsim.app.scenarios import load_config
from legsim.core.layout import layout_of
from legsim.physics.model.build import build_quadruped_spec
from legsim.physics.model.build_biped import build_biped_spec
from legsim.physics.terrain.surfaces import make_terrain
from legsim.robots.biped import describe_biped
from legsim.robots.quadruped import describe_quadruped

CHROMIUM = "/usr/bin/chromium"  # Debian's chromium (.ci/run installs it); Playwright drives it


@dataclass(frozen=True)
class Case:
    """A run to replay: ``argv`` of ``legsim run``; the indicator is stable where the margin of the
    judged point ("com" or "zmp") is ≥ ``stable_from_m``; frames tested are clearly stable above
    ``inside_m`` and clearly not below ``outside_m`` [m]; ``all_feet``: feet down when standing."""

    argv: tuple[str, ...]
    duration_s: float
    judged: str
    stable_from_m: float
    inside_m: float
    outside_m: float
    all_feet: int


CASES = {
    # a standing quadruped (all feet down) pushed sideways hard enough to tip over, fall check off;
    # stable within the 2 cm tolerance of the support polygon (task/support.py)
    "quadruped": Case(("stand", "--duration", "1.2", "--set", "fall.enabled=false", "--set",
                       'faults=[{at_s=0.5, kind="push", force_N=300.0, direction_deg=90.0, duration_s=0.3}]'),
                      1.2, "com", -0.02, 0.05, -0.05, 4),
    # the walking biped pushed sideways in its first steps: its ZMP reaches the soles' edges; stable
    # at least 2 mm inside (sim/metrics.py's INSIDE_MARGIN_M), frames tested 1 cm inside or within
    # 0.5 mm of the edge (the centre of pressure cannot leave the loaded points' hull)
    "biped": Case(("biped", "--duration", "2.0", "--set", "fall.enabled=false", "--set",
                   'faults=[{at_s=1.3, kind="push", force_N=15.0, direction_deg=90.0, duration_s=0.2}]'),
                  2.0, "zmp", 0.002, 0.01, 0.0005, 2),
}  # fmt: skip
LOADED_N = 1.0  # [N] a sole whose vertical force exceeds this is in the biped's support polygon (sim/recorder.py)


@pytest.fixture(scope="module", params=list(CASES))
def case(request) -> Case:
    return CASES[request.param]


@pytest.fixture(scope="module")
def run_folder(case, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("replay")
    done = legsim_process("run", *case.argv, "--out", str(out), cwd=out)
    assert done.returncode == 0, done.stderr
    return Path(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def page(run_folder):
    """The replay page loaded in headless Chromium; page.requests: every URL the page asked for."""
    playwright = pytest.importorskip("playwright.sync_api")
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM)
        tab = browser.new_page(viewport={"width": 1280, "height": 760})
        tab.requests = []
        tab.on("request", lambda request: tab.requests.append(request.url))
        tab.goto((run_folder / "replay.html").resolve().as_uri())
        tab.wait_for_function("window.legsimReplay && window.legsimReplay.ready", timeout=60_000)
        print(f"replay ready {tab.evaluate('window.legsimReplay.timing.ready_ms'):.0f} ms after navigation")
        yield tab
        browser.close()


def compiled_model(cfg) -> mujoco.MjModel:
    """The run's robot on its terrain, built from the robot's own description."""
    terrain = make_terrain(cfg.terrain)
    if cfg.robot.source == "builtin:biped":
        return build_biped_spec(describe_biped(cfg.biped), cfg.sim.physics_dt, terrain).compile()
    return build_quadruped_spec(describe_quadruped(cfg.robot), cfg.sim.physics_dt, terrain).compile()


@dataclass(frozen=True)
class Expected:
    """Per logged row: ``t`` [s], ``margin`` [m] of the judged point (> 0 inside the support
    polygon, < 0 outside, −inf without one), ``hull`` (h, 2) [m] the polygon's vertices, ``zmp``
    (2,) [m] the centre of pressure."""

    t: np.ndarray
    margin: np.ndarray
    hull: list[np.ndarray]
    zmp: np.ndarray


def expected_geometry(run: Path) -> Expected:
    """The support polygon, the ZMP and the judged point's margin at every logged row: for point
    feet the hull of the feet in contact, the ZMP Σ F_z p / Σ F_z of the feet, the COM's margin;
    for soles the hull of the corners of the soles carrying more than LOADED_N, the run's logged
    ZMP and its margin."""
    cfg = load_config(str(run / "config.toml"), [], None, None)[1]
    layout = layout_of(cfg.robot.source)
    model = compiled_model(cfg)
    data = mujoco.MjData(model)
    col = logged_rows(run)
    joints = model.jnt_qposadr[[model.joint(j).id for j in layout.joint_names]]
    corners = {leg: [i for i in range(model.nsite) if model.site(i).name.startswith(f"{leg}_foot_")] for leg in layout.legs}
    margins, hulls, zmps = [], [], []
    for i in range(len(col["time_s"])):
        data.qpos[:3] = [col[f"base_pos_w_{a}_m"][i] for a in "xyz"]
        data.qpos[3:7] = [col[f"base_quat_q{c}"][i] for c in "wxyz"]
        data.qpos[joints] = [col[f"{j}_q_rad"][i] for j in layout.joint_names]
        mujoco.mj_kinematics(model, data)
        feet, forces, contact = foot_data(col, i, layout.legs)
        if layout.points_per_foot == 1:
            points, point = feet[contact, :2], model.body_mass @ data.xipos[:, :2] / model.body_mass.sum()
            load = np.maximum(forces[:, 2], 0.0)
            zmp = load @ feet[:, :2] / load.sum() if load.sum() > 1.0 else np.full(2, np.nan)
        else:
            loaded = [leg for leg, fz in zip(layout.legs, forces[:, 2]) if fz > LOADED_N]
            points = data.site_xpos[[s for leg in loaded for s in corners[leg]], :2].reshape(-1, 2)
            point = zmp = np.array([col["zmp_w_x_m"][i], col["zmp_w_y_m"][i]])
        zmps.append(zmp)
        try:
            hull = points[ConvexHull(points).vertices]
        except (QhullError, ValueError):  # fewer than 3 points, or all on a line: no polygon with an inside
            margins.append(-np.inf)
            hulls.append(np.unique(points, axis=0))
            continue
        hulls.append(hull)
        edges = [abs(cross_2d(b - a, point - a)) / np.linalg.norm(b - a) for a, b in zip(hull, np.roll(hull, -1, 0))]
        inside = PolygonPath(hull).contains_point(point)
        margins.append(min(edges) if inside else -min(edges))
    return Expected(col["time_s"], np.array(margins), hulls, np.array(zmps))


def cross_2d(u: np.ndarray, v: np.ndarray) -> float:
    """z of u × v for plane vectors: |u × v| / |u| is v's distance from the line along u."""
    return float(u[0] * v[1] - u[1] * v[0])


def set_slider(page, t: float) -> None:
    """Move the time slider to t [s] as a user would (input event), wait until it is painted."""
    page.eval_on_selector("#slider", "(s, t) => { s.value = String(t); s.dispatchEvent(new Event('input')); }", t)
    page.evaluate("window.legsimReplay.drawn()")


def scene_pixels(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.locator("#view3d").screenshot())).convert("RGB"), dtype=float)


def test_no_network_and_scene_drawn(page, run_folder, case):
    assert set(page.requests) == {(run_folder / "replay.html").resolve().as_uri()}
    pixels = scene_pixels(page)
    colours = np.unique(pixels.reshape(-1, 3), axis=0)
    assert len(colours) > 50 and pixels.std() > 10.0  # a drawn scene, not a blank canvas
    api = page.evaluate("({d: window.legsimReplay.duration_s, t: window.legsimReplay.time_s})")
    assert api == {"d": pytest.approx(case.duration_s, abs=1e-6), "t": 0}


def frame_rows(page, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the page's frame times [s] from the start, the logged row each frame shows)."""
    frame_times = np.array(page.evaluate("window.legsimReplay.frame_times_s"))
    return frame_times, np.searchsorted(t, t[0] + frame_times - 1e-9)


def test_slider_moves_robot_and_stability_matches_data(page, run_folder, case):
    """The indicator: green where the judged point is clearly inside, red where it is clearly not,
    its text naming the point and the margin."""
    expected = expected_geometry(run_folder)
    frame_times, rows = frame_rows(page, expected.t)
    margin = expected.margin[rows]
    inside = [ft for ft, m in zip(frame_times, margin) if m > case.inside_m]
    outside = [ft for ft, m in zip(frame_times, margin) if m < case.outside_m]
    assert inside and outside, "the scenario must have the judged point clearly inside and clearly outside"
    page.uncheck("#follow")  # a fixed camera: only the robot and its overlays move
    set_slider(page, inside[0])
    assert page.get_attribute("#stability", "data-stable") == "true"
    assert page.evaluate("window.legsimReplay.time_s") == pytest.approx(inside[0])
    text = page.text_content("#stability")
    point = {"com": "COM projection on", "zmp": "ZMP (COP) inside"}[case.judged]
    assert text.startswith(f"stable: {point} the support polygon (margin ")
    inside_margin = margin[list(frame_times).index(inside[0])]
    assert float(text.split("margin ")[1].split()[0]) == pytest.approx(100 * inside_margin, abs=0.051)  # [cm]
    standing = scene_pixels(page)
    set_slider(page, outside[0])
    assert page.get_attribute("#stability", "data-stable") == "false"
    assert page.text_content("#stability").startswith("UNSTABLE: ")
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
DRAWN_M = 1e-4  # [m] the page's coordinates are rounded to 4 decimals
POLYGON_COLOUR = "rgb(90,200,110)"  # the support polygon's faces


def logged_rows(run: Path) -> dict[str, np.ndarray]:
    log = pq.read_table(run / "timeseries.parquet")
    return {name: log.column(name).to_numpy() for name in log.column_names}


def foot_data(col: dict[str, np.ndarray], row: int, legs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(feet (f, 3) [m], foot forces in the world (f, 3) [N], in contact (f,) bool) at ``row``."""
    feet = np.array([[col[f"{leg}_foot_pos_w_{a}_m"][row] for a in "xyz"] for leg in legs])
    forces = np.array([[col[f"{leg}_foot_force_w_{a}_N"][row] for a in "xyz"] for leg in legs])
    return feet, forces, np.array([col[f"{leg}_contact"][row] > 0 for leg in legs])


def clear_frame(col, row: int, layout, feet_down: int | None) -> bool:
    """Whether ``row`` is one the test can judge: the feet in contact push > CLEAR_FORCE_N, the
    others carry nothing, and (``feet_down``) that many are down, else (None) some are up, some
    down and the joint powers have both signs."""
    _, forces, contact = foot_data(col, row, layout.legs)
    magnitude = np.linalg.norm(forces, axis=1)
    if not (np.all(magnitude[contact] > CLEAR_FORCE_N) and np.all(magnitude[~contact] == 0)):
        return False
    if feet_down is not None:
        return contact.sum() == feet_down
    power = np.array([col[f"{j}_tau_Nm"][row] * col[f"{j}_qd_radps"][row] for j in layout.joint_names])
    return 0 < contact.sum() < len(layout.legs) and (power > CLEAR_POWER_W).any() and (power < -CLEAR_POWER_W).any()


SCENE_TRACES = """() => { const d = document.getElementById('view3d').data;
  return {ax: d[2].x, ay: d[2].y, az: d[2].z, colour: d[4].marker.color, text: d[4].text,
          mx: d[4].x, my: d[4].y, faces: d[1].facecolor, ox: d[3].x, oy: d[3].y,
          bars: Array.from(document.querySelectorAll('#power .bar')).map(b => b.style.background)}; }"""


def clear_frames(page, run: Path, case: Case) -> list[tuple[float, int]]:
    """(frame time [s], logged row) of a frame with every foot down and of one with some lifted."""
    col = logged_rows(run)
    layout = layout_of(load_config(str(run / "config.toml"), [], None, None)[1].robot.source)
    frame_times, rows = frame_rows(page, col["time_s"])
    return [next((ft, r) for ft, r in zip(frame_times, rows) if clear_frame(col, r, layout, feet_down))
            for feet_down in (case.all_feet, None)]


def test_force_arrows_and_power_colours_match_the_data(page, run_folder, case):
    """At a frame with every foot down and at one with some lifted: an arrow from each foot in
    contact, tip − foot = (0.3 m / m g)·F (length ∝ force, along it), none from a lifted foot;
    each joint's dot (and bar) red where τ·q̇ > 0, blue where < 0, labelled with τ·q̇ [W]."""
    col = logged_rows(run_folder)
    cfg = load_config(str(run_folder / "config.toml"), [], None, None)[1]
    layout = layout_of(cfg.robot.source)
    model = compiled_model(cfg)
    m_per_N = ARROW_M_PER_WEIGHT / (model.body_mass.sum() * -model.opt.gravity[2])
    signs = set()
    for frame_time, row in clear_frames(page, run_folder, case):
        set_slider(page, frame_time)
        drawn = page.evaluate(SCENE_TRACES)
        feet, forces, contact = foot_data(col, row, layout.legs)
        arrows = np.array([drawn[a] for a in ("ax", "ay", "az")], dtype=float).T.reshape(-1, 3, 3)  # start, tip, gap
        assert len(arrows) == contact.sum() and np.isnan(arrows[:, 2]).all()
        np.testing.assert_allclose(arrows[:, 0], feet[contact], atol=DRAWN_M)
        np.testing.assert_allclose(arrows[:, 1] - arrows[:, 0], m_per_N * forces[contact], atol=2 * DRAWN_M)
        power = np.array([col[f"{j}_tau_Nm"][row] * col[f"{j}_qd_radps"][row] for j in layout.joint_names])
        clear = np.abs(power) > CLEAR_POWER_W
        n = layout.n_joints
        colours, labels, bars = drawn["colour"][-n:], drawn["text"][-n:], drawn["bars"]
        assert len(bars) == n and [label.split()[0] for label in labels] == list(layout.joint_names)
        assert [c for c, ok in zip(colours, clear) if ok] == [RED if p > 0 else BLUE for p in power[clear]]
        assert [b for b, ok in zip(bars, clear) if ok] == [BAR_RED if p > 0 else BAR_BLUE for p in power[clear]]
        assert [float(label.split()[-2]) for label in labels] == pytest.approx(power, abs=0.051)
        signs |= set(np.sign(power[clear]))
    assert signs == {-1.0, 1.0}


def test_support_polygon_and_zmp_drawn_as_the_data(page, run_folder, case):
    """At a frame with every foot down and at one with some lifted: the polygon's outline runs
    through the vertices of the expected support polygon (closed; a line between two feet without
    an inside), its faces fill it (h − 2 triangles of a fan), and the ZMP marker stands at the
    expected centre of pressure."""
    expected = expected_geometry(run_folder)
    for frame_time, row in clear_frames(page, run_folder, case):
        set_slider(page, frame_time)
        drawn = page.evaluate(SCENE_TRACES)
        hull = expected.hull[row]
        outline = np.column_stack([drawn["ox"], drawn["oy"]])
        assert len(hull) >= 2 and len(outline) == len(hull) + 1  # a tipping quadruped may stand on two feet
        np.testing.assert_allclose(outline[0], outline[-1])
        distance = np.linalg.norm(outline[:-1, None] - hull[None], axis=-1)  # drawn vertex × expected vertex
        assert np.all(distance.min(axis=1) < DRAWN_M) and np.all(distance.min(axis=0) < DRAWN_M)
        assert drawn["faces"].count(POLYGON_COLOUR) == max(len(hull) - 2, 0)
        zmp = drawn["text"].index("ZMP")
        np.testing.assert_allclose([drawn["mx"][zmp], drawn["my"][zmp]], expected.zmp[row], atol=DRAWN_M)


def test_replay_command_rebuilds_and_prints_path(run_folder, tmp_path):
    page_file = run_folder / "replay.html"
    page_file.unlink()
    done = legsim_process("replay", str(run_folder), cwd=tmp_path)  # no display here: prints the path only
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == str(page_file)
    assert page_file.stat().st_size < 15e6
    bad = legsim_process("replay", str(tmp_path), cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "not a run folder" in bad.stderr
