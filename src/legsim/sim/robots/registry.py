"""``robot.source``: which robot a run simulates, and the config defaults it brings.

A small registry: ``builtin:<name>`` entries (the parametric quadruped and the zoo packs in
``legsim/robots/*.toml``; other robot families register themselves with :func:`register_robot`)
and robot files (``.urdf`` / ``.xml``, imported by physics/model/import_file.py). Each entry gives

- ``defaults(raw)``: config tables the robot brings, laid under the scenario (defaults <- robot
  <- scenario <- --set), so that a zoo robot or an imported file walks without hand tuning;
- ``build(cfg, terrain)``: (description, MjSpec) of the robot on the terrain; the description
  has ``legs`` (LegGeometry), ``total_mass`` [kg] and ``armature`` [kg·m²] and the spec names
  its joints, actuators and foot sites after core/layout.py.
"""

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib.resources import files
from pathlib import Path
from typing import Any, Callable

from pydantic import ValidationError

from legsim.core.config import Config
from legsim.core.config.base import check_path
from legsim.core.config.robot_file import RobotFileConfig
from legsim.core.errors import LegsimInputError

DEFAULT_SOURCE = "builtin:quadruped"
PACK_DIR = files("legsim") / "robots"


@dataclass(frozen=True)
class RobotKind:
    """description: one line for ``legsim robots``; defaults: raw config -> config tables;
    build: (cfg, terrain) -> (description, MjSpec); run: a loop of its own, (cfg, rng, progress)
    -> RunOutcome, or None for the quadruped's loop (sim/loop.py), whose signals the plots, the
    replay and the comparison overlays draw."""

    description: str
    defaults: Callable[[dict], dict]
    build: Callable[[Config, Any], tuple[Any, Any]]
    run: Callable[..., Any] | None = None


BUILTIN_ROBOTS: dict[str, RobotKind] = {}


def register_robot(name: str, kind: RobotKind) -> None:
    """Make ``builtin:<name>`` selectable."""
    BUILTIN_ROBOTS[name] = kind


def robot_kind(source: str) -> RobotKind:
    """The registry entry of a ``robot.source`` value; LegsimInputError for an unknown one."""
    if source.startswith("builtin:"):
        name = source.removeprefix("builtin:")
        if name not in BUILTIN_ROBOTS:
            raise LegsimInputError(
                f"robot.source {source!r}: unknown built-in robot; built-in robots are "
                f"{', '.join('builtin:' + n for n in BUILTIN_ROBOTS)}, or give a .urdf/.xml path"
            )
        return BUILTIN_ROBOTS[name]
    return FILE_ROBOT


def robot_defaults(raw: dict) -> dict:
    """The config tables the robot named in a raw (unvalidated) config brings."""
    robot = raw.get("robot", {})
    source = robot.get("source", DEFAULT_SOURCE) if isinstance(robot, dict) else DEFAULT_SOURCE
    if not isinstance(source, str):
        return {}  # build_config reports the bad type
    try:
        check_path("robot.source", source)
    except ValueError:
        return {}  # build_config reports the unusable path
    return robot_kind(source).defaults(raw)


def own_loop(cfg: Config) -> Callable[..., Any] | None:
    """The loop ``cfg.robot.source`` runs in when it is not the quadruped's (RobotKind.run)."""
    return robot_kind(cfg.robot.source).run


def runs_quadruped_loop(cfg: Config) -> bool:
    """Whether the run has the quadruped loop's signals (plots, replay, overlays draw them)."""
    return own_loop(cfg) is None


def build_robot(cfg: Config, terrain) -> tuple[Any, Any]:
    """(description, MjSpec) of ``cfg.robot.source`` on ``terrain``."""
    return robot_kind(cfg.robot.source).build(cfg, terrain)


# -- the parametric quadruped and the zoo packs --------------------------------------------------
def _build_quadruped(cfg: Config, terrain) -> tuple[Any, Any]:
    from legsim.physics.model.build import build_quadruped_spec
    from legsim.robots.quadruped import describe_quadruped

    desc = describe_quadruped(cfg.robot)
    return desc, build_quadruped_spec(desc, cfg.sim.physics_dt, terrain)


def read_pack(name: str) -> dict:
    """A zoo pack's TOML (``legsim/robots/<name>.toml``): [pack] metadata plus config tables."""
    return tomllib.loads((PACK_DIR / f"{name}.toml").read_text(encoding="utf-8"))


def _register_packs() -> None:
    for entry in sorted(PACK_DIR.iterdir(), key=lambda e: e.name):
        if not entry.name.endswith(".toml"):
            continue
        name = entry.name.removesuffix(".toml")
        pack = read_pack(name)
        tables = {k: v for k, v in pack.items() if k != "pack"}
        register_robot(name, RobotKind(pack["pack"]["description"], lambda raw, t=tables: t, _build_quadruped))


_register_packs()


# -- the biped (its own loop: sim/biped_loop.py) ---------------------------------------------------
def _build_biped_as_quadruped(cfg: Config, terrain) -> tuple[Any, Any]:
    raise LegsimInputError(
        "builtin:biped runs in its own loop (legsim run biped, legsim analyze joint --robot biped); "
        "this command takes quadrupeds: builtin:<name> from legsim robots or a .urdf/.xml file"
    )


def _run_biped(cfg: Config, rng, progress):
    from legsim.sim.biped_loop import run_biped

    return run_biped(cfg, rng, progress)


register_robot("biped", RobotKind(
    "Nao-sized biped, ~5 kg, 12 DOF, ZMP preview walking (scenarios biped, biped_stand, biped_slope, biped_push)",
    lambda raw: {}, _build_biped_as_quadruped, _run_biped,
))


# -- robot files -----------------------------------------------------------------------------------
def _file_defaults(raw: dict) -> dict:
    try:
        options = RobotFileConfig.model_validate(raw.get("robot_file", {}))
    except ValidationError:
        return {}  # build_config reports it
    return import_robot(raw["robot"]["source"], options).defaults


def _build_file(cfg: Config, terrain) -> tuple[Any, Any]:
    from legsim.physics.model.import_file import build_imported_spec

    robot = import_robot(cfg.robot.source, cfg.robot_file)
    desc = robot.description(cfg.robot.rotor_inertia * cfg.robot.gear_ratio**2)
    return desc, build_imported_spec(robot.file, robot.plan, cfg.sim.physics_dt, terrain, desc.armature)


FILE_ROBOT = RobotKind("a URDF or MJCF file", _file_defaults, _build_file)


def import_robot(source: str, options: RobotFileConfig):
    """The imported robot (sim/robots/imported.py), cached per file version and options."""
    path = Path(source)
    stamp = path.stat().st_mtime_ns if path.is_file() else 0
    return _import_cached(source, stamp, options.model_dump_json())


@lru_cache(maxsize=16)
def _import_cached(source: str, stamp: int, options_json: str):
    from legsim.sim.robots.imported import import_robot_file

    return import_robot_file(source, RobotFileConfig.model_validate_json(options_json))
