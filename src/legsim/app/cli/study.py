"""The studies of the seeds' claims on the command line: ``legsim study fopid-vs-pid`` (the biped)
and ``legsim study delay-compensation``."""

import json
from pathlib import Path
from typing import Annotated

import typer

from legsim.app.cli.options import check_out_dir, parse_number
from legsim.app.cli.printing import rich_table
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
    n, duration_s = _study_options(seeds, duration, out)
    from legsim.app.studies import fopid as study_fopid

    result = study_fopid.study(n, duration_s, progress=lambda text: typer.echo(text, err=True))
    return _publish_study(out, "study-fopid-vs-pid", result, study_fopid, "legsim study fopid-vs-pid (biped)", 170)


def _study_options(seeds: str, duration: str, out: Path) -> tuple[int, float]:
    """--seeds and --duration read and checked, --out checked, before anything runs."""
    n, duration_s = parse_number("--seeds", seeds, int), parse_number("--duration", duration, float)
    if not 1 <= n <= MAX_STUDY_SEEDS or not 1.0 <= duration_s <= 600.0:
        raise LegsimInputError(f"--seeds must be in 1 .. {MAX_STUDY_SEEDS} and --duration in [1, 600] s")
    check_out_dir(out)
    return n, duration_s


def _publish_study(out: Path, name: str, result: dict, module, title: str, width: int) -> int:
    """The study folder (study.json, study.md from module.markdown_table) under out, the table
    (module.HEADER, module.table_rows) printed, the folder as the last line."""
    from rich.console import Console

    from legsim.app.output.rundir import folder_name, publish

    text = json.dumps(result, indent=2)

    def fill(tmp: Path) -> None:
        (tmp / "study.json").write_text(text, encoding="utf-8")
        (tmp / "study.md").write_text(module.markdown_table(result), encoding="utf-8")

    folder = publish(out, folder_name(name), fill)
    Console(width=width).print(rich_table(title, module.HEADER, module.table_rows(result)))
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
    n, duration_s = _study_options(seeds, duration, out)
    from legsim.app.studies import delay as study_delay

    result = study_delay.study(scenario, n, duration_s, set_, progress=lambda text: typer.echo(text, err=True))
    title = f"legsim study delay-compensation {scenario} (delays {result['delay_steps']} control steps)"
    return _publish_study(out, "study-delay-compensation", result, study_delay, title, 200)
