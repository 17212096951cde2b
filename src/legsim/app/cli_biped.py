"""Biped additions to the command line: ``legsim study fopid-vs-pid``."""

import json
from pathlib import Path
from typing import Annotated

import typer

from legsim.core.errors import LegsimInputError

MAX_STUDY_SEEDS = 1000  # walks per controller pair; each is a --duration run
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
    if not 1 <= n <= MAX_STUDY_SEEDS or not 1.0 <= duration_s <= 600.0:
        raise LegsimInputError(f"--seeds must be in 1 .. {MAX_STUDY_SEEDS} and --duration in [1, 600] s")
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
