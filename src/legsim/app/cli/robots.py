"""The robot commands: ``legsim robots`` and ``legsim check-model``, and the ``--robot`` /
``--package-path`` options that ``run`` and ``compare`` share (they become ``--set`` overrides
of robot.source and robot_file.package_paths)."""

import json
from typing import Annotated, Optional

import typer

from legsim.core.errors import LegsimInputError

RobotOpt = Annotated[
    Optional[str], typer.Option("--robot", metavar="SOURCE", help="robot.source: builtin:<name> or a .urdf/.xml file.")
]
PackagePathOpt = Annotated[
    Optional[list[str]],
    typer.Option("--package-path", metavar="NAME=DIR", help="Where package://NAME/... meshes live."),
]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", metavar="KEY=VALUE", help="Override a config key, e.g. robot_file.feet.FL=lf_foot."),
]


def robot_sets(robot: str | None, package_paths: list[str] | None) -> list[str]:
    """--robot and --package-path as ``--set`` assignments (values quoted as TOML strings); a bare
    built-in name (``--robot biped``) stands for ``builtin:<name>``."""
    from legsim.sim.robots.registry import BUILTIN_ROBOTS

    if robot in BUILTIN_ROBOTS:
        robot = f"builtin:{robot}"
    sets = [] if robot is None else [f"robot.source={json.dumps(robot)}"]
    for item in package_paths or []:
        name, sep, folder = item.partition("=")
        if not sep or not name.strip() or not folder.strip() or "." in name:
            raise LegsimInputError(f"--package-path {item!r}: expected NAME=DIR, e.g. a1_description=/opt/a1")
        sets.append(f"robot_file.package_paths.{name.strip()}={json.dumps(folder.strip())}")
    return sets


def robots_command() -> None:
    """List the built-in robots (robot.source = builtin:<name>), one line each."""
    from legsim.sim.robots.registry import BUILTIN_ROBOTS

    for name, kind in BUILTIN_ROBOTS.items():
        typer.echo(f"builtin:{name:<12} {kind.description}")


def check_model_command(
    robot: Annotated[str, typer.Argument(help="builtin:<name> or a .urdf/.xml file.")],
    package_paths: PackagePathOpt = None,
    sets: SetOpt = None,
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
