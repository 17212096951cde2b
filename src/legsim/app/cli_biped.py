"""The studies of the seeds' claims on the command line: ``legsim study fopid-vs-pid`` (the biped)
and ``legsim study delay-compensation``."""

import json
from pathlib import Path
from typing import Annotated

import typer

from legsim.core.errors import LegsimInputError

study_app = typer.Typer(add_completion=False, help="Studies that measure a seed's claims.")


@study_app.command("fopid-vs-pid")
def fopid_vs_pid_command(
    seeds: Annotated[str, typer.Option(metavar="N", help="Seeds of the walk comparison.")] = "10",
    duration: Annotated[str, typer.Option(metavar="S", help="Simulated time of each walk, s.")] = "20",
    out: Annotated[Path, typer.Option(help="Folder that receives the study folder.")] = Path("runs"),
) -> int:
    """Seed 001's FOPID-versus-PID claims on the biped: hip step, walk over seeds, ground stiffness
    x5, thigh inertia ±30 %, FOPID memory length; table, study.json and study.md (folder: last line)."""
    from legsim.app.cli import _check_out_dir, _number, _rich_table

    n, duration_s = _number("--seeds", seeds, int), _number("--duration", duration, float)
    if n < 1 or not 1.0 <= duration_s <= 600.0:
        raise LegsimInputError("--seeds must be >= 1 and --duration in [1, 600] s")
    _check_out_dir(out)
    from rich.console import Console

    from legsim.app.rundir import folder_name, publish
    from legsim.app.study_fopid import HEADER, markdown_table, study, table_rows

    result = study(n, duration_s, progress=lambda text: typer.echo(text, err=True))
    text = json.dumps(result, indent=2)
    def fill(tmp: Path) -> None:
        (tmp / "study.json").write_text(text, encoding="utf-8")
        (tmp / "study.md").write_text(markdown_table(result), encoding="utf-8")

    folder = publish(out, folder_name("study-fopid-vs-pid"), fill)
    Console(width=170).print(_rich_table("legsim study fopid-vs-pid (biped)", HEADER, table_rows(result)))
    typer.echo(str(folder))
    return 0


@study_app.command("delay-compensation")
def delay_compensation_command(
    scenario: Annotated[str, typer.Argument(help="Built-in scenario name or TOML file.")] = "slow_bus",
    seeds: Annotated[str, typer.Option(metavar="N", help="Seeds of the trot comparison.")] = "3",
    duration: Annotated[str, typer.Option(metavar="S", help="Simulated time of each trot, s.")] = "10",
    set_: Annotated[list[str] | None, typer.Option("--set", help="Override a config key, dotted.key=value.")] = None,
    out: Annotated[Path, typer.Option(help="Folder that receives the study folder.")] = Path("runs"),
) -> int:
    """The plain PID and each control.delay_compensation (predict, lead, smith) on the scenario's
    buses (seed 003's slow CAN by default): hip and knee margins at the mean and the worst delay,
    and the trot over seeds; table, study.json and study.md (folder: last line)."""
    from legsim.app.cli import _check_out_dir, _number, _rich_table

    n, duration_s = _number("--seeds", seeds, int), _number("--duration", duration, float)
    if n < 1 or not 1.0 <= duration_s <= 600.0:
        raise LegsimInputError("--seeds must be >= 1 and --duration in [1, 600] s")
    _check_out_dir(out)
    from rich.console import Console

    from legsim.app.rundir import folder_name, publish
    from legsim.app.study_delay import HEADER, markdown_table, study, table_rows

    result = study(scenario, n, duration_s, set_, progress=lambda text: typer.echo(text, err=True))
    text = json.dumps(result, indent=2)

    def fill(tmp: Path) -> None:
        (tmp / "study.json").write_text(text, encoding="utf-8")
        (tmp / "study.md").write_text(markdown_table(result), encoding="utf-8")

    folder = publish(out, folder_name("study-delay-compensation"), fill)
    title = f"legsim study delay-compensation {scenario} (delays {result['delay_steps']} control steps)"
    Console(width=200).print(_rich_table(title, HEADER, table_rows(result)))
    typer.echo(str(folder))
    return 0
