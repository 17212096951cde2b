"""``legsim export``: a run or the robot in the formats of other tools — ``mcap`` (a run for
Foxglove), ``dbc`` (the bridge's CAN frames), ``fmu`` (the plant as an FMI co-simulation FMU).
docs/interfaces.md describes each."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from legsim.app.cli.options import RobotOpt, ScenarioArg, SeedOpt, SetOpt, parse_seed_duration, robot_sets
from legsim.app.cli.views import RunArg
from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError

export_app = typer.Typer(add_completion=False, help="Export a run or the robot for other tools (Foxglove, CAN, FMI).")


@export_app.command("mcap")
def mcap_command(
    run: RunArg,
    out: Annotated[Optional[Path], typer.Option(help="MCAP file to write (default RUN/run.mcap).")] = None,
) -> int:
    """Write RUN as an MCAP file with Foxglove schemas (frames, scene, joint states, IMU, summary); prints its path."""
    from legsim.app.output.mcap_export import export_mcap

    typer.echo(str(export_mcap(run, run / "run.mcap" if out is None else out)))
    return 0


@export_app.command("dbc")
def dbc_command(
    robot: RobotOpt = None,
    out: Annotated[Path, typer.Option(help="DBC file to write.")] = Path("legsim.dbc"),
) -> int:
    """Write the DBC file of the bridge's CAN frames for a robot (default: the scenario default's); prints its path."""
    from legsim.app.bridge.frames import dbc_text
    from legsim.core.layout import layout_of

    cfg = load_config("default", robot_sets(robot, None), None, None)[1]
    text = dbc_text(layout_of(cfg.robot.source))
    if out.is_dir():
        raise LegsimInputError(f"--out {str(out)!r}: is a folder, expected a .dbc file path")
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as err:
        raise LegsimInputError(f"--out {str(out)!r}: cannot write ({err.strerror})") from None
    typer.echo(str(out))
    return 0


@export_app.command("fmu")
def fmu_command(
    scenario: ScenarioArg = "default",
    sets: SetOpt = None,
    seed: SeedOpt = None,
    robot: RobotOpt = None,
    out: Annotated[Path, typer.Option(help="FMU file to write.")] = Path("robot.fmu"),
) -> int:
    """Write the robot plant of a scenario as an FMI 2.0 co-simulation FMU (joint torques in, bus readings out); prints its path."""  # noqa: E501
    from legsim.app.output.fmu_export import export_fmu

    seed_n, _ = parse_seed_duration(seed, None)
    cfg = load_config(scenario, [*robot_sets(robot, None), *(sets or [])], seed_n, None)[1]
    typer.echo(str(export_fmu(cfg, out)))
    return 0
