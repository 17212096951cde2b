"""``legsim live [SCENARIO]``: run a scenario paced to real time with a viser page on 127.0.0.1
(app/views/live.py)."""

import signal
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console

from legsim.app.cli.options import (
    DurationOpt,
    OutOpt,
    ScenarioArg,
    SeedOpt,
    SetOpt,
    check_out_dir,
    parse_number,
    parse_seed_duration,
)
from legsim.app.cli.printing import EXIT_CODES, print_summary, stop_line
from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError

LIVE_DURATION_S = 60.0  # [s] default simulated time of a live session


def live_command(
    scenario: ScenarioArg = "default",
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    rate: Annotated[str, typer.Option(metavar="X", help="Fraction of real time, (0, 1].")] = "1",
    port: Annotated[str, typer.Option(metavar="N", help="Port on 127.0.0.1 (the next free one if taken).")] = "8080",
    out: OutOpt = Path("runs"),
) -> int:
    """Simulate in real time with a 3D page on http://127.0.0.1:PORT and controls for gains, gait,
    velocity command and pushes; starts when a browser connects; writes a run folder at the end
    of --duration (default 60 s), on the page's stop button or on Ctrl-C."""
    seed_n, duration_s = parse_seed_duration(seed, duration)
    rate_x, port_n = parse_number("--rate", rate, float), parse_number("--port", port, int)
    if not 0 < rate_x <= 1:
        raise LegsimInputError(f"--rate {rate}: expected a fraction of real time in (0, 1]")
    if not 1024 <= port_n <= 65535:
        raise LegsimInputError(f"--port {port}: expected a port number in [1024, 65535]")
    name, cfg = load_config(scenario, sets or [], seed_n, LIVE_DURATION_S if duration_s is None else duration_s)
    check_out_dir(out)
    import threading

    import viser

    from legsim.app.views.live import Change, LiveSession, add_controls, add_ground, set_camera
    from legsim.app.output.geometry import robot_model
    from legsim.app.output.rundir import save_run
    from legsim.core.layout import layout_of
    from legsim.physics.render.poses import PoseProbe
    from legsim.sim.loop import run

    server = viser.ViserServer(host="127.0.0.1", port=port_n, verbose=False)
    _, terrain, model = robot_model(cfg)
    session = LiveSession(server, cfg, PoseProbe(model, layout_of(cfg.robot.source).joint_names), rate_x)
    add_ground(server, terrain)
    set_camera(server, cfg)
    add_controls(server, session, cfg)
    connected = threading.Event()
    server.on_client_connect(lambda _: connected.set())
    typer.echo(f"legsim live: open http://127.0.0.1:{server.get_port()} (the simulation starts when a browser connects)",
               err=True)  # fmt: skip
    connected.wait()
    typer.echo("live: client connected, simulating", err=True)
    previous = signal.signal(signal.SIGINT, lambda *_: session.changes.put(Change("stop", {})))
    try:
        outcome = run(cfg, np.random.default_rng(cfg.sim.seed), None, session)
        trace = outcome.traceback
    finally:
        signal.signal(signal.SIGINT, previous)
        server.stop()
    saved = save_run(out, f"live-{name}", cfg, outcome, trace)
    print_summary(Console(stderr=True), outcome.summary, f"legsim live {name}", saved)
    line = stop_line(outcome.message, saved, trace)
    if line:
        typer.echo(f"legsim: {line}", err=True)
    typer.echo(str(saved.folder))
    return EXIT_CODES[saved.status]
