"""``legsim bridge``: run a scenario with its joint controller outside legsim, lock-step over
ZeroMQ or a serial line with the robot's CAN frames (app/bridge/); the run folder is written as
``legsim run``'s."""

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.console import Console

from legsim.app.cli.options import (DurationOpt, OutOpt, RobotOpt, ScenarioArg, SeedOpt, SetOpt, check_out_dir,
                                    parse_number, parse_seed_duration, robot_sets)
from legsim.app.cli.printing import EXIT_CODES, print_summary, stop_line
from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError

MAX_TIMEOUT_S, MAX_WAIT_S = 60.0, 3600.0


def bridge_command(
    scenario: ScenarioArg = "default",
    endpoint: Annotated[Optional[str], typer.Option(metavar="tcp://HOST:PORT", help="Where to listen, e.g. tcp://127.0.0.1:5555 (loopback unless --allow-remote).")] = None,  # noqa: E501
    serial: Annotated[Optional[str], typer.Option(metavar="PORT", help="A serial port (pyserial name or URL) instead of --endpoint: the same frames to a board.")] = None,  # noqa: E501
    baud: Annotated[str, typer.Option(metavar="BIT/S", help="Baud rate of --serial.")] = "1000000",
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    out: OutOpt = Path("runs"),
    robot: RobotOpt = None,
    timeout: Annotated[str, typer.Option(metavar="S", help="Deadline of each answer, s: a later one is a deadline miss.")] = "1.0",  # noqa: E501
    wait: Annotated[str, typer.Option(metavar="S", help="How long to wait for the controller's HELLO, s.")] = "60",
    allow_remote: Annotated[bool, typer.Option("--allow-remote", help="Allow a non-loopback HOST (the bridge has no authentication).")] = False,  # noqa: E501
) -> int:
    """Simulate a scenario with an external joint controller, lock-step over ZeroMQ or a serial line (CAN frames of `legsim export dbc`); writes a run folder (last line printed)."""  # noqa: E501
    from legsim.app.bridge.links import HELLO, SerialLink, ZmqLink
    from legsim.app.bridge.server import Bridge, check_endpoint

    seed_n, duration_s = parse_seed_duration(seed, duration)
    if (endpoint is None) == (serial is None):
        raise LegsimInputError("give one of --endpoint tcp://127.0.0.1:PORT (ZeroMQ) or --serial PORT (a serial line)")
    if endpoint is not None:
        check_endpoint(endpoint, allow_remote)
    baud_n = parse_number("--baud", baud, int)
    if not 300 <= baud_n <= 100_000_000:
        raise LegsimInputError(f"--baud {baud}: expected a whole number in 300 .. 100000000")
    timeout_s, wait_s = parse_number("--timeout", timeout, float), parse_number("--wait", wait, float)
    if not 0 < timeout_s <= MAX_TIMEOUT_S:
        raise LegsimInputError(f"--timeout {timeout}: expected seconds in (0, {MAX_TIMEOUT_S:g}]")
    if not 0 < wait_s <= MAX_WAIT_S:
        raise LegsimInputError(f"--wait {wait}: expected seconds in (0, {MAX_WAIT_S:g}]")
    name, cfg = load_config(scenario, [*robot_sets(robot, None), *(sets or [])], seed_n, duration_s)
    check_out_dir(out)
    from legsim.app.output.rundir import save_run

    link = ZmqLink(endpoint) if endpoint is not None else SerialLink(serial, baud_n)
    where = endpoint or f"serial {serial} at {baud_n} bit/s"
    try:
        bridge = Bridge(cfg, link, timeout_s)
        scope = "" if serial else " (any address it names: --allow-remote)" if allow_remote else " (loopback only)"
        typer.echo(f"legsim bridge: listening on {where}{scope}; waiting for a controller's HELLO", err=True)
        if not link.wait_for(HELLO, wait_s):
            why = "interrupted (Ctrl-C)" if link.interrupted else f"no controller said HELLO within {wait_s:g} s"
            raise LegsimInputError(f"{where}: {why}; nothing simulated (a client: examples/bridge_pd_client.py)")
        outcome, counts = bridge.run()
    finally:
        link.close(goodbye=True)
    saved = save_run(out, name, cfg, outcome, outcome.traceback)
    print_summary(Console(), outcome.summary, f"legsim bridge {name}", saved)
    typer.echo(f"legsim bridge: {counts.ticks} ticks, {counts.answered} answered, {counts.deadline_misses} deadline "
               f"misses, {counts.stale_answers} stale and {counts.bad_answers} bad answers", err=True)  # fmt: skip
    line = stop_line(outcome.message, saved, outcome.traceback)
    if line:
        typer.echo(f"legsim: {line}", err=True)
    typer.echo(str(saved.folder))
    return EXIT_CODES[saved.status]
