"""``legsim export``: ``c`` (the scenario's joint controller as a C99 library with its report) and
``pil`` (that library on QEMU's STM32F405, replaying a SIL run's inputs). app/deploy/ does the work."""

from pathlib import Path
from typing import Annotated, Optional

import typer

from legsim.app.cli.options import RobotOpt, ScenarioArg, SetOpt, check_out_dir, parse_number, robot_sets
from legsim.app.scenarios import load_config
from legsim.core.config.control import C_EXPORTABLE, CONTROLLERS, ControlConfig
from legsim.core.errors import LegsimInputError

export_app = typer.Typer(add_completion=False, help="The joint controller as C for a microcontroller; SIL and PIL checks.")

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
    if numeric in ("q15", "q31") and "numeric" in ControlConfig.model_fields:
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
