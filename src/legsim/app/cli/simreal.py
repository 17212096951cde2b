"""The sim-to-real commands: ``legsim log inspect`` (what a robot log holds), ``legsim replay-log``
(the twin driven by a log, compared with it), ``legsim calibrate`` (config keys identified from
logs) and ``legsim excite`` (bench excitation references). docs/sim-to-real.md describes them."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from legsim.app.cli.options import SetOpt
from legsim.core.errors import LegsimInputError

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


def excite_command(
    scenario: ScenarioOpt = "default",
    joint: Annotated[str, typer.Option("--joint", help="Joints to excite: FL_hip, FL_hip,FL_knee or a leg (FL).")] = "FL",
    signal: Annotated[str, typer.Option("--signal", help="chirp, multisine or prbs.")] = "chirp",
    duration: Annotated[float, typer.Option("--duration", help="Length, s.")] = 20.0,
    amplitude: Annotated[float, typer.Option("--amplitude", help="Largest amplitude, rad (reduced to the "
                                             "joint's range and torque limit).")] = 0.3,
    f0: Annotated[float, typer.Option("--f0", help="Lowest frequency, Hz.")] = 0.2,
    f1: Annotated[float, typer.Option("--f1", help="Highest frequency, Hz.")] = 4.0,
    sets: SetOpt = None,
    out: Annotated[Path, typer.Option("--out", help="The CSV to write.")] = Path("excitation.csv"),
) -> None:
    """Write bench excitation references (time_s, <joint>_qref_rad, <joint>_q_rad) as CSV; replay
    them on the twin with `legsim replay-log FILE --set robot.fixed_base=true`."""
    from legsim.app.simreal.excite import excitation, pick_joints, write_csv
    from legsim.core.layout import layout_of

    _, cfg = scenario_config(scenario, sets)
    layout = layout_of(cfg.robot.source)
    joints = pick_joints(joint, layout.joint_names, layout.legs)
    if out.suffix.lower() != ".csv" or (out.parent.exists() and not out.parent.is_dir()):
        raise LegsimInputError(f"--out {str(out)!r}: expected a .csv file in an existing folder")
    if not out.parent.is_dir():
        raise LegsimInputError(f"--out {str(out)!r}: no folder {str(out.parent)!r}")
    columns, amplitudes = excitation(cfg, joints, signal, duration, amplitude, f0, f1)
    write_csv(out, columns)
    for name, value in amplitudes.items():
        typer.echo(f"{name}: amplitude {value:.3g} rad" + ("" if value >= amplitude else f" (reduced from {amplitude:g})"))
    typer.echo(str(out))


def calibrate_command(
    logs: Annotated[list[Path], typer.Argument(help="One or more logs (as for replay-log).")],
    params: Annotated[list[str], typer.Option("--params", metavar="KEY[=LO:HI],...",
                                              help="Numeric config keys to identify, with bounds (default start/3 .. start*3).")],
    out: Annotated[Path, typer.Option("--out", help="The folder to write (must not exist).")],
    scenario: Annotated[str, typer.Option("--scenario", help="The twin's scenario (built-in name or .toml).")] = "default",
    drive: DriveOpt = "reference",
    columns: ColumnsOpt = None,
    sets: SetOpt = None,
    fit: Annotated[Optional[str], typer.Option("--fit", metavar="SIGNAL,...", help="Signals to fit (default: every one "
                                               "the logs hold of q_rad, tau_Nm, current_A, voltage_V, foot_force_n_N, "
                                               "base_roll_rad, base_pitch_rad).")] = None,
    validate: Annotated[Optional[Path], typer.Option("--validate", metavar="LOG", help="A held-out log replayed before "
                                                     "and after.")] = None,
    workers: Annotated[Optional[int], typer.Option("--workers", help="Local processes (default: every core).")] = None,
    ray: Annotated[Optional[str], typer.Option("--ray", metavar="ADDRESS", help="Run the residuals on Ray.")] = None,
    max_iterations: Annotated[int, typer.Option("--max-iterations", help="Solver evaluations (least_squares) or "
                                                "generations (cma) at most.")] = 20,
    solver: Annotated[str, typer.Option("--solver", help="least_squares (trust-region reflective) or cma (CMA-ES, "
                                        "for residuals that jump).")] = "least_squares",
    segment: Annotated[Optional[float], typer.Option("--segment", metavar="S", help="Replay each log in windows of S "
                                                     "seconds, each from the log's state at its start (multiple "
                                                     "shooting: for --drive torque, which drifts).")] = None,
) -> None:
    """Identify config keys from robot logs by least squares on the replay; write calibrated.toml
    (loadable by `legsim run`), report.md and calibration.json into OUT (its path is the last line)."""
    from legsim.app.simreal.calibration_run import prepare_calibration, run_calibration

    job = prepare_calibration(logs, params, out, scenario, drive, columns, sets or [], fit, validate, workers, ray,
                              max_iterations, solver, segment)  # fmt: skip
    for line in run_calibration(job):
        typer.echo(line)
