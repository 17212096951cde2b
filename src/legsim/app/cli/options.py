"""The arguments and options several ``legsim`` commands share, and the reading of their values.

A value that cannot be used is a LegsimInputError naming the option (cli.main prints it as one
line and exits 2). --seed, --duration and the other numbers are taken as text and read here, so
that the message names the option instead of typer's generic one."""

import json
import os
import tempfile
from pathlib import Path
from typing import Annotated, Optional

import typer

from legsim.core.config.io import MAX_DIGITS
from legsim.core.errors import LegsimInputError

ScenarioArg = Annotated[str, typer.Argument(help="Built-in scenario name or path to a .toml file.")]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", metavar="KEY=VALUE", help="Override a config key, e.g. contact.mu_static=1.0."),
]
SeedOpt = Annotated[Optional[str], typer.Option(metavar="N", help="Seed of the run's generator (sim.seed).")]
DurationOpt = Annotated[Optional[str], typer.Option(metavar="S", help="Simulated time, s (sim.duration_s).")]
OutOpt = Annotated[Path, typer.Option(help="Folder that receives the run folder.")]
RobotOpt = Annotated[
    Optional[str], typer.Option("--robot", metavar="SOURCE", help="robot.source: builtin:<name> or a .urdf/.xml file.")
]
PackagePathOpt = Annotated[
    Optional[list[str]],
    typer.Option("--package-path", metavar="NAME=DIR", help="Where package://NAME/... meshes live."),
]


def parse_number(option: str, text: str | None, kind: type[int] | type[float]) -> int | float | None:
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


def parse_seed_duration(seed: str | None, duration: str | None) -> tuple[int | None, float | None]:
    """(--seed as a whole number, --duration as seconds), each None when not given."""
    return parse_number("--seed", seed, int), parse_number("--duration", duration, float)


def check_out_dir(out: Path) -> None:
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


def robot_sets(robot: str | None, package_paths: list[str] | None) -> list[str]:
    """--robot and --package-path as ``--set`` assignments of robot.source and
    robot_file.package_paths (values quoted as TOML strings); a bare built-in name (``--robot
    biped``) stands for ``builtin:<name>``."""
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
