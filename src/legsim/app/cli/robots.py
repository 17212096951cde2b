"""The robot commands: ``legsim robots`` and ``legsim check-model``, and the warnings about an
imported robot file that ``run`` and ``compare`` print."""

import json
from typing import Annotated, Optional

import typer

from legsim.app.cli.options import PackagePathOpt, robot_sets

CheckSetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", metavar="KEY=VALUE", help="Override a config key, e.g. robot_file.feet.FL=lf_foot."),
]


def robots_command() -> None:
    """List the built-in robots (robot.source = builtin:<name>), one line each."""
    from legsim.sim.robots.registry import BUILTIN_ROBOTS

    for name, kind in BUILTIN_ROBOTS.items():
        typer.echo(f"builtin:{name:<12} {kind.description}")


def check_model_command(
    robot: Annotated[str, typer.Argument(help="builtin:<name> or a .urdf/.xml file.")],
    package_paths: PackagePathOpt = None,
    sets: CheckSetOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the report as one JSON object.")] = False,
) -> int:
    """Check that a robot can be simulated: masses, inertia repairs, joints and motors, legs and
    feet, standing torque margin, M(q) over leg postures. Exit 1 when it cannot stand, 2 when it
    cannot be loaded."""
    from legsim.app.scenarios import load_config

    _, cfg = load_config("default", [*robot_sets(robot, package_paths), *(sets or [])], None, None)
    from legsim.app.check_model import check_model, summary_lines

    result = check_model(cfg)
    if as_json:
        typer.echo(json.dumps(result.report, indent=2, allow_nan=False, default=str))
    else:
        typer.echo("\n".join(summary_lines(result.report)))
    return 0 if result.ok else 1


def warn_robot_repairs(cfg) -> None:
    """One ``legsim: warning:`` line on stderr per link an imported robot file had repaired and
    per leg whose joint names contradict its position."""
    if cfg.robot.source.startswith("builtin:"):
        return
    from legsim.sim.robots.registry import import_robot

    desc = import_robot(cfg.robot.source, cfg.robot_file).desc
    for repair in desc.repairs + desc.warnings:
        typer.echo(f"legsim: warning: {cfg.robot.source}: {repair}", err=True)
