"""The ``legsim`` command line: ``run``, ``compare``, ``analyze``, ``scenarios`` and ``config``.

Bad input (a LegsimInputError or a usage error such as an unknown option) prints exactly one line
``legsim: error: <message>`` on stderr, exits 2 and writes nothing. A run exits 0 for status ok or
fell and 1 for diverged or error; its run folder path is the last line on stdout."""

import os
import sys
import tempfile
import traceback
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from legsim import __version__
from legsim.app.cli.study import study_app
from legsim.app.cli.hysteresis import analyze_hysteresis_command
from legsim.app.cli.robots import (
    PackagePathOpt,
    RobotOpt,
    check_model_command,
    robot_sets,
    robots_command,
    warn_robot_repairs,
)
from legsim.app.cli.views import has_display, replay_command, video_command
from legsim.app.output.summary_table import summary_table
from legsim.app.scenarios import builtin_scenarios, load_config
from legsim.core.config import Config
from legsim.core.config.io import MAX_DIGITS, to_toml
from legsim.core.errors import LegsimInputError, error_line, one_line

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
    robot: RobotOpt = None,
    package_path: PackagePathOpt = None,
    viewer: Annotated[bool, typer.Option("--viewer", help="Show the run in MuJoCo's viewer (needs a display).")] = False,
) -> int:
    """Simulate a scenario and write a run folder; its path is the last line printed."""
    seed_n, duration_s = _number("--seed", seed, int), _number("--duration", duration, float)
    name, cfg = load_config(scenario, [*robot_sets(robot, package_path), *(sets or [])], seed_n, duration_s)
    warn_robot_repairs(cfg)
    _check_out_dir(out)
    if viewer and not has_display():
        raise LegsimInputError("--viewer: no display (DISPLAY and WAYLAND_DISPLAY are unset); "
                               "look at the run with `legsim replay RUN` or `legsim video RUN` instead")  # fmt: skip
    from legsim.app.output.rundir import (
        save_run,  # heavy (mujoco, matplotlib, pyarrow): only once input is valid
    )

    outcome, traceback_text = _simulate(cfg, viewer)
    saved = save_run(out, name, cfg, outcome, traceback_text)
    print_summary(Console(), outcome.summary, f"legsim run {name}", saved)
    line = stop_line(outcome.message, saved, traceback_text)
    if line:
        typer.echo(f"legsim: {line}", err=True)
    typer.echo(str(saved.folder))
    return EXIT_CODES[saved.status]


@app.command("compare")
def compare_command(
    scenario: ScenarioArg = "default",
    controllers: Annotated[
        str, typer.Option(metavar="A,B,...", help="Joint controllers to compare, e.g. pid,smc,fopid,adrc.")
    ] = "pid,smc,fopid,adrc",
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    out: OutOpt = Path("runs"),
    robot: RobotOpt = None,
    package_path: PackagePathOpt = None,
) -> int:
    """Run one scenario and seed with each controller; write a comparison folder (last line printed)."""
    from legsim.app.studies.compare import parse_controllers

    seed_n, duration_s = _number("--seed", seed, int), _number("--duration", duration, float)
    names = parse_controllers(controllers)
    robot_args = robot_sets(robot, package_path)
    configs = {c: load_config(scenario, [*robot_args, *(sets or []), f"control.joint={c}"], seed_n, duration_s)
               for c in names}
    warn_robot_repairs(next(iter(configs.values()))[1])
    _check_out_dir(out)
    from legsim.app.studies.compare import ControllerRun, header, save_comparison, table_rows
    from legsim.app.output.write_steps import ERROR_FILE, failure_line

    runs = []
    for controller, (name, cfg) in configs.items():
        typer.echo(f"{controller}:", err=True)
        outcome, traceback_text = _simulate(cfg)
        runs.append(ControllerRun(controller, cfg, outcome, traceback_text))
    saved = save_comparison(out, name, runs)
    title = f"legsim compare {name} (seed {runs[0].cfg.sim.seed})"
    console = Console(width=max(Console().width, 170))  # 11 columns: never squeeze them to 80
    print_table(console, lambda: _rich_table(title, header(), table_rows(runs)), saved)
    if saved.failures:
        typer.echo(f"legsim: {failure_line(saved.failures, saved.folder / ERROR_FILE)}", err=True)
    typer.echo(str(saved.folder))
    return max(EXIT_CODES[saved.status], *(EXIT_CODES[r.outcome.status] for r in runs))


analyze_app = typer.Typer(
    add_completion=False, help="Linear analysis of a control loop (margins, step, plots); motor hysteresis from a loop."
)
app.add_typer(analyze_app, name="analyze")


@analyze_app.command("joint")
def analyze_joint_command(
    scenario: ScenarioArg = "default",
    controller: Annotated[
        Optional[str], typer.Option(help="Controller, e.g. fopid (default: fopid with --tune-pm, else control.joint).")
    ] = None,
    joint: Annotated[str, typer.Option(help="Joint kind (abad, hip, knee: the FL one) or name, e.g. RR_knee.")] = "hip",
    sets: SetOpt = None,
    tune_pm: Annotated[
        Optional[str], typer.Option(metavar="DEG", help="Tune the FOPID for this phase margin (0..90 deg).")
    ] = None,
    crossover_hz: Annotated[
        Optional[str], typer.Option(metavar="HZ", help="Gain crossover to tune for; default: the PID's.")
    ] = None,
    step: Annotated[str, typer.Option(metavar="RAD", help="Reference step of the step response, rad.")] = "0.2",
    delay_steps: Annotated[str, typer.Option(metavar="N", help="Transport delay, control samples.")] = "0",
    out: Annotated[Path, typer.Option(help="Folder that receives the analysis folder.")] = Path("runs"),
    as_json: Annotated[bool, typer.Option("--json", help="Print only the JSON object on stdout.")] = False,
    robot: RobotOpt = None,
) -> int:
    """Margins, crossover and step metrics of one joint loop (JSON and table), Bode and step plots
    in <out>/analyze-joint-<controller>-<UTC time>/ (its path is the last line printed)."""
    pm_deg, target_hz = _number("--tune-pm", tune_pm, float), _number("--crossover-hz", crossover_hz, float)
    step_rad, delay_n = _number("--step", step, float), _number("--delay-steps", delay_steps, int)
    sets = [*robot_sets(robot, None), *(sets or [])]
    _, cfg = load_config(scenario, sets, None, None)
    _check_out_dir(out)
    from legsim.analysis.joint_analysis import joint_analysis
    from legsim.app.output.joint_analysis import fill_analysis_folder, table
    from legsim.app.output.rundir import folder_name, publish, summary_json

    kind = controller or ("fopid" if pm_deg is not None else cfg.control.joint)
    analysis = joint_analysis(cfg, kind, joint, pm_deg, step_rad, delay_n, target_hz)
    text = summary_json(analysis.report)
    folder = publish(out, folder_name(f"analyze-joint-{kind}"), lambda tmp: fill_analysis_folder(tmp, analysis, text))
    if not as_json:
        Console().print(_rich_table(f"legsim analyze joint {kind} ({analysis.report['joint']})", *table(analysis)))
    typer.echo(text, nl=False)
    typer.echo(str(folder), err=as_json)
    return 0


analyze_app.command("hysteresis")(analyze_hysteresis_command)
app.add_typer(study_app, name="study")


@app.command("scenarios")
def scenarios_command() -> None:
    """List the built-in scenarios, one line each."""
    scenarios = builtin_scenarios()
    width = max(map(len, scenarios))
    for name, description in scenarios.items():
        typer.echo(f"{name:<{width}}  {description}")


@app.command("config")
def config_command(scenario: ScenarioArg = "default", sets: SetOpt = None) -> None:
    """Print the fully resolved config as TOML (every key, its value and unit)."""
    typer.echo(to_toml(load_config(scenario, sets or [], None, None)[1]), nl=False)


app.command("robots")(robots_command)
app.command("check-model")(check_model_command)
app.command("replay")(replay_command)
app.command("video")(video_command)


def _rich_table(title: str, header: list[str], rows: list[list[str]]):
    from rich.table import Table

    table = Table(title=title, title_justify="left")
    for i, column in enumerate(header):
        table.add_column(column, justify="left" if i < 2 else "right")
    for row in rows:
        table.add_row(*row)
    return table


def _check_out_dir(out: Path) -> None:
    """The run folder's parent must be (or become) a writable folder: say so before simulating."""
    try:
        existing = next((p for p in (out, *out.parents) if p.exists()), Path("."))
    except OSError as err:  # a name too long for the file system
        raise LegsimInputError(f"--out {str(out)!r}: {err.strerror}") from None
    if existing.exists() and not existing.is_dir():
        raise LegsimInputError(f"--out {str(out)!r}: {str(existing)!r} is a file, not a folder")
    try:  # os.access says yes to root on read-only and virtual file systems (/proc): try it
        os.rmdir(tempfile.mkdtemp(prefix=".legsim-write-check-", dir=existing))
    except OSError as err:
        raise LegsimInputError(f"--out {str(out)!r}: cannot create a folder in {str(existing)!r} ({err.strerror})") from None


def stop_line(message: str | None, saved, traceback_text: str | None) -> str | None:
    """The one stderr line of a run that stopped early (``message``) or whose folder lost a
    file to a writer that raised (``saved``: rundir.SavedRun); None when neither happened. A
    crash points at its traceback in error.txt."""
    from legsim.app.output.write_steps import ERROR_FILE, failure_line

    error_file = saved.folder / ERROR_FILE
    parts = []
    if message and traceback_text is None:
        parts.append(message)
    elif message:
        parts.append(f"run failed: {message}" + ("" if saved.failures else f" (traceback in {error_file})"))
    if saved.failures:
        parts.append(failure_line(saved.failures, error_file))
    return "; ".join(parts) or None


def print_summary(console: Console, summary: dict, title: str, saved) -> None:
    """Print the run's summary table (print_table)."""
    print_table(console, lambda: summary_table(summary, title=title), saved)


def print_table(console: Console, build, saved) -> None:
    """Print the table ``build()`` makes. One that cannot be made (its values are in the folder
    either way) gets one line instead of a traceback, or none when ``saved`` (rundir.SavedRun)
    lost a file: its line points at error.txt already."""
    try:
        table = build()
    except Exception as err:  # noqa: BLE001 - the folder is written; printing must not lose its path
        if not saved.failures:
            typer.echo(f"legsim: the summary table cannot be shown ({error_line(err)}); see {saved.folder}", err=True)
        return
    console.print(table)


def _number(option: str, text: str | None, kind: type[int] | type[float]) -> int | float | None:
    """``text`` read as ``kind`` (None stays None); anything else is a LegsimInputError naming it."""
    if text is None:
        return None
    try:
        return kind(text)
    except ValueError:
        expected = "a whole number" if kind is int else "a number"
        if text.strip().lstrip("+-").isdigit():  # int() reads at most MAX_DIGITS digits
            expected += f" of at most {MAX_DIGITS} digits"
        raise LegsimInputError(f"{option} {text!r}: expected {expected}") from None


def _simulate(cfg: Config, viewer: bool = False):
    """(RunOutcome, traceback text or None): an unexpected exception becomes status ``error``,
    with the data recorded up to it when the loop was already running. ``viewer``: show the run
    in MuJoCo's viewer, at real time (physics/render/viewer.py)."""
    from legsim.sim.compile_watch import announce_compiling, watch_compiles
    from legsim.sim.loop import RunOutcome, run

    hook = None
    if viewer:
        from legsim.physics.render.viewer import ViewerHook

        hook = ViewerHook()
    try:
        with _progress_bar(cfg.sim.duration_s) as progress, watch_compiles(on_first=announce_compiling):
            outcome = run(cfg, np.random.default_rng(cfg.sim.seed), progress, hook)
            return outcome, outcome.traceback
    except LegsimInputError:  # bad input found while building the model is still bad input
        raise
    except Exception as err:  # failed before the loop started: nothing recorded
        message = error_line(err)
        summary = {"status": "error", "error": message, "seed": cfg.sim.seed, "legsim_version": __version__}
        return RunOutcome("error", message, {}, summary), traceback.format_exc()
    finally:
        if hook is not None:
            hook.close()


@contextmanager
def _progress_bar(duration_s: float):
    """A rich progress bar over simulated time on stderr; yields the ``progress(sim_time_s)`` callback."""
    columns = (TextColumn("simulating"), BarColumn(), TextColumn("{task.completed:.1f}/{task.total:g} s"))
    with Progress(*columns, TimeElapsedColumn(), console=Console(stderr=True)) as bar:
        task = bar.add_task("simulate", total=duration_s)
        yield lambda sim_time_s: bar.update(task, completed=sim_time_s)


from legsim.app.cli.live import live_command  # noqa: E402  (it reuses this module's options)

app.command("live")(live_command)
from legsim.app.cli.campaign import campaign_app, sweep_command, tune_command  # noqa: E402 - reuses the helpers above

app.command("sweep")(sweep_command)
app.add_typer(campaign_app, name="campaign")
app.command("tune")(tune_command)


# MUJOCO_GL values mujoco accepts (mujoco/rendering/classic/gl_context.py); any other fails its import
MUJOCO_GL_VALUES = {"linux": ("egl", "osmesa", "glx"), "win32": ("wgl",), "darwin": ("cgl",)}
MUJOCO_GL_COMMON = ("glfw", "enable", "enabled", "on", "true", "1", "disable", "disabled", "off", "false", "0", "")


def check_environment() -> None:
    """The environment variables that decide whether legsim can start: MUJOCO_GL must name a GL
    backend mujoco knows (else its import fails, whatever the command)."""
    gl = os.environ.get("MUJOCO_GL")
    allowed = MUJOCO_GL_VALUES.get(sys.platform, ()) + MUJOCO_GL_COMMON
    if gl is not None and gl.lower().strip() not in allowed:
        backends = ", ".join(MUJOCO_GL_VALUES.get(sys.platform, ()) + ("glfw", "disable"))
        raise LegsimInputError(f"environment variable MUJOCO_GL={gl!r} is not a GL backend MuJoCo knows; "
                               f"allowed: {backends} (or unset it)")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    """Console entry point: runs the app and exits with its code (2 and one line on bad input)."""
    command = typer.main.get_command(app)
    try:
        check_environment()
        code = command.main(argv, prog_name="legsim", standalone_mode=False)
    except (LegsimInputError, UsageError) as err:
        message = err.format_message() if isinstance(err, UsageError) else str(err)
        typer.echo(f"legsim: error: {one_line(message)}", err=True)
        code = INPUT_ERROR_EXIT
    sys.exit(code if isinstance(code, int) else 0)
