"""The ``legsim`` command line: ``run``, ``scenarios`` and ``config``.

Bad input (a LegsimInputError or a usage error such as an unknown option) prints exactly one line
``legsim: error: <message>`` on stderr, exits 2 and writes nothing. A run exits 0 for status ok or
fell and 1 for diverged or error; its run folder path is the last line on stdout."""

import os
import sys
import traceback
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from legsim import __version__
from legsim.app.report import summary_table
from legsim.app.scenarios import builtin_scenarios, load_config
from legsim.core.config import Config
from legsim.core.config_io import to_toml
from legsim.core.errors import LegsimInputError

# click's UsageError (unknown option, bad value type ...), whether typer vendors click or depends on it
UsageError = typer.BadParameter.__base__
EXIT_CODES = {"ok": 0, "fell": 0, "diverged": 1, "error": 1}
INPUT_ERROR_EXIT = 2

app = typer.Typer(add_completion=False, help="legsim: a legged-robot control sandbox on MuJoCo.")

ScenarioArg = Annotated[str, typer.Argument(help="Built-in scenario name or path to a .toml file.")]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", metavar="KEY=VALUE", help="Override a config key, e.g. contact.mu_static=1.0."),
]

# --seed and --duration are parsed here, so that a bad value gets a message naming it
SeedOpt = Annotated[Optional[str], typer.Option(metavar="N", help="Seed of the run's generator (sim.seed).")]
DurationOpt = Annotated[Optional[str], typer.Option(metavar="S", help="Simulated time, s (sim.duration_s).")]
OutOpt = Annotated[Path, typer.Option(help="Folder that receives the run folder.")]


@app.callback(invoke_without_command=True)
def _root(ctx: typer.Context) -> None:
    """Without a command, print the help."""
    if ctx.invoked_subcommand is None:
        typer.echo(ctx.get_help())


@app.command("run")
def run_command(
    scenario: ScenarioArg = "default",
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    out: OutOpt = Path("runs"),
) -> int:
    """Simulate a scenario and write a run folder; its path is the last line printed."""
    seed_n, duration_s = _number("--seed", seed, int), _number("--duration", duration, float)
    name, cfg = load_config(scenario, sets or [], seed_n, duration_s)
    _check_out_dir(out)
    from legsim.app.rundir import save_run  # heavy (mujoco, matplotlib, pyarrow): only once input is valid

    outcome, traceback_text = _simulate(cfg)
    folder = save_run(out, name, cfg, outcome, traceback_text)
    Console().print(summary_table(outcome.summary, title=f"legsim run {name}"))
    if outcome.message:
        typer.echo(f"legsim: {_stop_reason(outcome.message, folder, traceback_text)}", err=True)
    typer.echo(str(folder))
    return EXIT_CODES[outcome.status]


@app.command("scenarios")
def scenarios_command() -> None:
    """List the built-in scenarios, one line each."""
    for name, description in builtin_scenarios().items():
        typer.echo(f"{name:<10} {description}")


@app.command("config")
def config_command(scenario: ScenarioArg = "default", sets: SetOpt = None) -> None:
    """Print the fully resolved config as TOML (every key, its value and unit)."""
    typer.echo(to_toml(load_config(scenario, sets or [], None, None)[1]), nl=False)


def _check_out_dir(out: Path) -> None:
    """The run folder's parent must be (or become) a writable folder: say so before simulating."""
    existing = next((p for p in (out, *out.parents) if p.exists()), Path("."))
    if existing.exists() and not existing.is_dir():
        raise LegsimInputError(f"--out {str(out)!r}: {str(existing)!r} is a file, not a folder")
    if not os.access(existing, os.W_OK):
        raise LegsimInputError(f"--out {str(out)!r}: {str(existing)!r} is not writable")


def _stop_reason(message: str, folder: Path, traceback_text: str | None) -> str:
    """Why a run stopped early, for stderr; a crash points at its traceback."""
    if traceback_text is None:
        return message
    return f"run failed: {message} (traceback in {folder / 'error.txt'})"


def _number(option: str, text: str | None, kind: type[int] | type[float]) -> int | float | None:
    """``text`` read as ``kind`` (None stays None); anything else is a LegsimInputError naming it."""
    if text is None:
        return None
    try:
        return kind(text)
    except ValueError:
        expected = "a whole number" if kind is int else "a number"
        raise LegsimInputError(f"{option} {text!r}: expected {expected}") from None


def _simulate(cfg: Config):
    """(RunOutcome, traceback text or None): an unexpected exception becomes status ``error``,
    with the data recorded up to it when the loop was already running."""
    from legsim.sim.loop import RunOutcome, run

    try:
        with _progress_bar(cfg.sim.duration_s) as progress:
            outcome = run(cfg, np.random.default_rng(cfg.sim.seed), progress)
            return outcome, outcome.traceback
    except LegsimInputError:  # bad input found while building the model is still bad input
        raise
    except Exception as err:  # failed before the loop started: nothing recorded
        message = " ".join(f"{type(err).__name__}: {err}".split())
        summary = {"status": "error", "error": message, "seed": cfg.sim.seed, "legsim_version": __version__}
        return RunOutcome("error", message, {}, summary), traceback.format_exc()


@contextmanager
def _progress_bar(duration_s: float):
    """A rich progress bar over simulated time on stderr; yields the ``progress(sim_time_s)`` callback."""
    columns = (TextColumn("simulating"), BarColumn(), TextColumn("{task.completed:.1f}/{task.total:g} s"))
    with Progress(*columns, TimeElapsedColumn(), console=Console(stderr=True)) as bar:
        task = bar.add_task("simulate", total=duration_s)
        yield lambda sim_time_s: bar.update(task, completed=sim_time_s)


def main(argv: list[str] | None = None) -> None:
    """Console entry point: runs the app and exits with its code (2 and one line on bad input)."""
    command = typer.main.get_command(app)
    try:
        code = command.main(argv, prog_name="legsim", standalone_mode=False)
    except (LegsimInputError, UsageError) as err:
        message = err.format_message() if isinstance(err, UsageError) else str(err)
        typer.echo(f"legsim: error: {' '.join(message.split())}", err=True)
        code = INPUT_ERROR_EXIT
    sys.exit(code if isinstance(code, int) else 0)
