"""The sim-to-real commands: ``legsim log inspect`` (what a robot log holds), ``legsim replay-log``
(the twin driven by a log, compared with it), ``legsim calibrate`` (config keys identified from
logs) and ``legsim excite`` (bench excitation references). docs/sim-to-real.md describes them."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from legsim.app.cli.options import SetOpt

log_app = typer.Typer(help="Robot logs: what a log holds, as legsim reads it.", no_args_is_help=True)

LogArg = Annotated[Path, typer.Argument(help="A log: .parquet, .csv, .bag, .mcap, .db3 or a ROS 2 bag folder.")]
ColumnsOpt = Annotated[
    Optional[Path], typer.Option("--columns", metavar="MAP.toml", help="Column map: [log] time, [log.columns].")
]
ScenarioOpt = Annotated[str, typer.Argument(help="The twin's scenario (built-in name or .toml).")]


def scenario_config(scenario: str, sets: list[str] | None, duration_s: float | None = None):
    """(name, Config) of the twin's scenario with ``--set`` and the log's duration."""
    from legsim.app.scenarios import load_config

    return load_config(scenario, sets or [], None, duration_s)


@log_app.command("inspect")
def inspect_command(log: LogArg, scenario: ScenarioOpt = "default", columns: ColumnsOpt = None,
                    sets: SetOpt = None) -> None:
    """Read a log as legsim does (mapped, checked, resampled to the control rate) and say what it holds."""
    from legsim.app.simreal.inspect import inspect_lines
    from legsim.app.simreal.log import load_log
    from legsim.core.layout import layout_of

    _, cfg = scenario_config(scenario, sets)
    layout = layout_of(cfg.robot.source)
    for line in inspect_lines(load_log(log, layout, cfg.sim.control_dt, columns), layout):
        typer.echo(line)


DriveOpt = Annotated[str, typer.Option("--drive", help="torque: the logged joint torques; reference: the logged "
                                       "joint references through the scenario's joint controller.")]


def replay_log_command(
    log: LogArg,
    scenario: ScenarioOpt = "default",
    drive: DriveOpt = "reference",
    columns: ColumnsOpt = None,
    sets: SetOpt = None,
    apply_offset: Annotated[bool, typer.Option("--apply-offset", help="Shift the log by the estimated time "
                                               "offset before comparing.")] = False,
    out: Annotated[Path, typer.Option(help="Folder that receives the run folder.")] = Path("runs"),
) -> int:
    """Drive the twin by a robot log from its first state; write a run folder with comparison.md
    and overlay plots (its path is the last line printed)."""
    from legsim.app.cli.options import check_out_dir
    from legsim.app.cli.printing import EXIT_CODES
    from legsim.app.simreal.log import load_log
    from legsim.app.simreal.replay import check_drive
    from legsim.core.layout import layout_of

    _, probe = scenario_config(scenario, sets)
    layout = layout_of(probe.robot.source)
    robot_log = load_log(log, layout, probe.sim.control_dt, columns)
    check_drive(robot_log, layout, drive)
    name, cfg = scenario_config(scenario, sets, robot_log.duration_s)
    check_out_dir(out)
    from legsim.app.output.rundir import save_run
    from legsim.app.simreal.compare import compare, comparison_writer
    from legsim.app.simreal.replay import replay_log

    outcome = replay_log(cfg, robot_log, drive)
    offset_s = 0.0
    if apply_offset:
        gap = compare(outcome.columns, robot_log, layout)
        offset_s = gap.offset_s if gap is not None else 0.0
    writer = comparison_writer(robot_log, layout, drive, outcome.status, outcome.columns, offset_s)
    saved = save_run(out, f"replay-{name}", cfg, outcome, outcome.traceback, writer)
    gap = compare(outcome.columns, robot_log, layout, offset_s)
    if gap is not None:
        typer.echo(f"joint RMSE {gap.joint_rmse_rad:.4g} rad, time offset {1e3 * gap.offset_s:.2f} ms "
                   f"(status {outcome.status}{': ' + outcome.message if outcome.message else ''})")  # fmt: skip
    typer.echo(str(saved.folder))
    return EXIT_CODES[saved.status]
