"""``legsim export``: a run, the robot or its joint controller in the formats of other tools —
``mcap`` (a run for Foxglove), ``dbc`` (the bridge's CAN frames), ``fmu`` (the plant as an FMI
co-simulation FMU), ``c`` (the scenario's joint controller as a C99 library with its report) and
``pil`` (that library on QEMU's STM32F405, replaying a SIL run's inputs). docs/interfaces.md and
docs/deploy.md describe them; app/output/ and app/deploy/ do the work."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from legsim.app.cli.options import (RobotOpt, ScenarioArg, SeedOpt, SetOpt, check_out_dir, parse_number,
                                    parse_seed_duration, robot_sets)
from legsim.app.cli.views import RunArg
from legsim.app.scenarios import load_config
from legsim.core.config.control import C_EXPORTABLE, CONTROLLERS
from legsim.core.errors import LegsimInputError

export_app = typer.Typer(add_completion=False, help="Export a run, the robot or its joint controller for other tools "
                         "(Foxglove, CAN, FMI, C for a microcontroller with SIL and PIL checks).")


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


NumericOpt = Annotated[str, typer.Option(metavar="FORMAT", help="float64 | float32 (q15 | q31 where the law has them).")]
NEW_OUT_HELP = "The export folder to create (must not exist)."


def _config(scenario: str, sets: list[str] | None, robot: str | None, controller: str | None, duration_s: float | None,
            numeric: str):
    """The scenario's config with --set, --robot, --controller and, for a Q format, control.numeric =
    the format where the config has it (the Q models are built from it; float32 is exported from the
    float64 model, the same operations rounded to float32); control.implementation = "python": the
    export generates its C from the Python model and compares the two (a run folder of a SIL run
    has "c")."""
    if controller is not None and controller not in CONTROLLERS:
        raise LegsimInputError(f"--controller {controller!r}: expected one of {', '.join(C_EXPORTABLE)} "
                               f"(the controllers with a C export)")
    joint = [*([] if controller is None else [f'control.joint="{controller}"']), 'control.implementation="python"']
    if numeric in ("q15", "q31"):
        joint.append(f'control.numeric="{numeric}"')
    return load_config(scenario, [*robot_sets(robot, None), *(sets or []), *joint], None, duration_s)


@export_app.command("c")
def export_c_command(
    scenario: ScenarioArg = "default",
    out: Annotated[Path, typer.Option(help=NEW_OUT_HELP)] = ...,
    numeric: NumericOpt = "float64",
    sets: SetOpt = None,
    robot: RobotOpt = None,
    check_s: Annotated[str, typer.Option(metavar="S", help="Seconds of the scenario the SIL check runs.")] = "1.0",
) -> int:
    """Write the scenario's joint controller as C (legsim_ctrl.h, legsim_ctrl.c) with report.md into --out."""
    from legsim.app.deploy.export_c import check_new_folder, export_c

    name, cfg = _config(scenario, sets, robot, None, parse_number("--check-s", check_s, float), numeric)
    check_new_folder(out)
    check_out_dir(out.parent)
    typer.echo(str(export_c(cfg, name, out, numeric)))
    return 0


@export_app.command("pil")
def export_pil_command(
    run: Annotated[str, typer.Argument(help="A run folder (its config.toml), a built-in scenario or a .toml file.")],
    out: Annotated[Path, typer.Option(help=NEW_OUT_HELP)] = ...,
    controller: Annotated[Optional[str], typer.Option(help="control.joint to export: " + ", ".join(C_EXPORTABLE))] = None,
    numeric: NumericOpt = "float32",
    duration: Annotated[str, typer.Option(metavar="S", help="Seconds of recorded inputs.")] = "2.0",
    sets: SetOpt = None,
) -> int:
    """Record a SIL run's C inputs, replay them on QEMU's STM32F405 and compare bit for bit; report.md in --out."""
    from legsim.app.deploy.export_c import check_new_folder, export_pil

    source = Path(run) / "config.toml" if Path(run).is_dir() else run
    name, cfg = _config(str(source), sets, None, controller, parse_number("--duration", duration, float), numeric)
    check_new_folder(out)
    check_out_dir(out.parent)
    typer.echo(str(export_pil(cfg, name, out, numeric)))
    return 0
