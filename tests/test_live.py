"""``legsim live`` (acceptance 2 of issue 5): Chromium connects to the page, changes a joint gain
and applies a push through it, and the simulation's log shows it received both: one stdout line
per change and the run folder's events, stamped inside the simulated time."""

import json
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"  # Debian's chromium (.ci/run installs it)
DURATION_S = 60.0  # [s] simulated at most: the test stops the run from the page once both changes arrived
GAIN_LINE, PUSH_LINE = "gain kp = 55 (hip joints)", "push 70 N towards 90 deg for 0.1 s (trunk)"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_lines(lines: list[str], wanted: tuple[str, ...], timeout_s: float) -> None:
    """Until every ``wanted`` text is in a ``live: t = ...`` line of ``lines`` (read by a thread)."""
    deadline = time.monotonic() + timeout_s
    while not all(any(l.startswith("live: t = ") and w in l for l in list(lines)) for w in wanted):
        assert time.monotonic() < deadline, f"the simulation did not log {wanted}: {lines}"
        time.sleep(0.2)


def test_gain_and_push_reach_the_simulation(tmp_path):
    playwright = pytest.importorskip("playwright.sync_api")
    port = free_port()
    args = ["live", "stand", "--duration", str(DURATION_S), "--port", str(port), "--out", str(tmp_path)]
    live = subprocess.Popen([sys.executable, "-m", "legsim", *args], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(line.rstrip("\n") for line in live.stdout), daemon=True)
    reader.start()
    try:
        banner = live.stderr.readline()
        assert f"http://127.0.0.1:{port}" in banner, banner
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM)
            page = browser.new_page(viewport={"width": 800, "height": 600})
            page.goto(f"http://127.0.0.1:{port}")
            kp_hip = page.get_by_label("kp hip", exact=True)
            kp_hip.wait_for(timeout=60_000)
            kp_hip.fill("55", force=True)  # force: no wait for idle animation frames (software WebGL)
            page.get_by_label("force [N]", exact=True).fill("70", force=True)
            # the page renders WebGL in software here: dispatch clicks, skip the wait for an idle frame
            page.get_by_role("button", name="push", exact=True).dispatch_event("click")
            wait_for_lines(lines, (GAIN_LINE, PUSH_LINE, "push ends (trunk)"), timeout_s=120)
            page.get_by_role("button", name="stop and save the run", exact=True).dispatch_event("click")
            live.wait(timeout=120)
            browser.close()
    finally:
        live.kill()
        reader.join(timeout=10)
    assert live.returncode == 0, live.stderr.read()
    print("\n".join(line for line in lines if line.startswith("live: ")))
    folder = Path(lines[-1])
    events = json.loads((folder / "summary.json").read_text())["events"]
    received = {e["event"] for e in events if 0.0 <= e["time_s"] <= DURATION_S}
    assert "live: gain kp = 55" in received and "live: push 70 N towards 90 deg for 0.1 s" in received
    assert "live: push ends" in received


@pytest.mark.parametrize(
    "option, value, expected",
    [("--rate", "2", "--rate 2: expected a fraction of real time in (0, 1]"),
     ("--port", "80", "--port 80: expected a port number in [1024, 65535]")],
)  # fmt: skip
def test_bad_live_options(tmp_path, option, value, expected):
    done = subprocess.run([sys.executable, "-m", "legsim", "live", option, value], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2 and done.stderr == f"legsim: error: {expected}\n"
    assert list(tmp_path.iterdir()) == []


def test_gait_switch_acts_on_the_running_loop():
    """Switching to ``stand`` through the session's queue keeps the default trot's robot standing:
    every foot down over the last half second and the trunk where it started (the trot would
    walk ~0.2 m in that time), and the change is a run event."""
    viser = pytest.importorskip("viser")
    import numpy as np

    from legsim.app.views.live import Change, LiveSession
    from legsim.app.scenarios import load_config
    from legsim.core.layout import JOINT_NAMES, LEGS
    from legsim.physics.render.poses import PoseProbe
    from legsim.app.output.geometry import robot_model
    from legsim.sim.loop import run

    _, cfg = load_config("default", [], None, 2.0)
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        probe = PoseProbe(robot_model(cfg)[2], JOINT_NAMES)
        session = LiveSession(server, cfg, probe, rate=1.0, echo=lambda *a, **k: None)
        session.changes.put(Change("gait", {"gait": "stand"}))
        outcome = run(cfg, np.random.default_rng(0), None, session)
    finally:
        server.stop()
    assert outcome.status == "ok", outcome.message
    c = outcome.columns
    last = c["time_s"] >= 1.5
    assert all((c[f"{leg}_contact"][last] > 0).all() for leg in LEGS)
    moved = np.hypot(c["base_pos_w_x_m"][-1] - c["base_pos_w_x_m"][0], c["base_pos_w_y_m"][-1] - c["base_pos_w_y_m"][0])
    assert moved < 0.02
    assert {"time_s": 0.0, "event": "live: gait stand", "target": "robot"} in outcome.summary["events"]
