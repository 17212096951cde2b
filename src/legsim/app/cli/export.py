"""``legsim export``: a run or the robot in the formats of other tools — ``mcap`` (a run for
Foxglove), ``dbc`` (the bridge's CAN frames), ``fmu`` (the plant as an FMI co-simulation FMU).
docs/interfaces.md describes each."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from legsim.app.cli.views import RunArg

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
