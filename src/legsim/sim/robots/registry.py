"""``robot.source``: which robot a run simulates, and the config defaults it brings.

A small registry: ``builtin:<name>`` entries (the parametric quadruped and the zoo packs in
``legsim/robots/*.toml``; other robot families register themselves with :func:`register_robot`)
and robot files (``.urdf`` / ``.xml``, imported by physics/model/import_file.py). Each entry gives

- ``defaults(raw)``: config tables the robot brings, laid under the scenario (defaults <- robot
  <- scenario <- --set), so that a zoo robot or an imported file walks without hand tuning;
- ``build(cfg, terrain)``: the Robot (sim/robots/robot.py) on the terrain: its layout, MjSpec,
  motors, planner and standing pose. Every robot runs in the one loop (sim/loop.py).
"""

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib.resources import files
from pathlib import Path
from typing import Any, Callable

from pydantic import ValidationError

from legsim.core.gaits import GAIT_PATTERNS
from legsim.core.config import Config
from legsim.core.config.base import check_path
from legsim.core.config.control import ControlConfig, per_kind_values
from legsim.core.config.robot_file import RobotFileConfig
from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_KINDS

DEFAULT_SOURCE = "builtin:quadruped"
PACK_DIR = files("legsim") / "robots"


@dataclass(frozen=True)
class RobotKind:
    """description: one line for ``legsim robots``; defaults: raw config -> config tables;
    build: (cfg, terrain) -> Robot."""

    description: str
    defaults: Callable[[dict], dict]
    build: Callable[[Config, Any], Any]  # -> sim/robots/robot.py's Robot (built on demand: it loads mujoco)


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
    return as_frequency_scale(robot_kind(source).defaults(raw))


def as_frequency_scale(defaults: dict) -> dict:
    """A robot's own step frequency (its packs' and scaled files' ``gait.step_frequency_hz``, the
    trot's at its size) as ``gait.frequency_scale`` = f / the table's trot frequency, so that every
    gait of core/gaits.py runs on the robot's time scale (a 3 Hz trot pack crawls at 1.2 × 0.8 Hz,
    not at 3 Hz); a user's gait.step_frequency_hz still sets the frequency itself."""
    gait = defaults.get("gait")
    if not isinstance(gait, dict) or "step_frequency_hz" not in gait:
        return defaults
    gait = dict(gait)
    gait["frequency_scale"] = gait.pop("step_frequency_hz") / GAIT_PATTERNS["trot"].step_frequency_hz
    return {**defaults, "gait": gait}


def build_robot(cfg: Config, terrain):
    """The Robot of ``cfg.robot.source`` on ``terrain``."""
    return robot_kind(cfg.robot.source).build(cfg, terrain)


# -- the parametric quadruped and the zoo packs --------------------------------------------------
def _build_quadruped(cfg: Config, terrain):
    from legsim.physics.model.build import build_quadruped_spec
    from legsim.robots.quadruped import describe_quadruped
    from legsim.sim.robots.quadruped import QuadrupedRobot

    desc = describe_quadruped(cfg.robot)
    return QuadrupedRobot(desc, build_quadruped_spec(desc, cfg.sim.physics_dt, terrain, cfg.robot.fixed_base))


def _refuse_fixed_base(cfg: Config) -> None:
    if cfg.robot.fixed_base:
        raise LegsimInputError(f"robot.fixed_base = true: {cfg.robot.source} has no bench rig; allowed with "
                               "builtin:quadruped and the zoo packs (legsim robots)")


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


# -- the biped ------------------------------------------------------------------------------------
def _build_biped(cfg: Config, terrain):
    from legsim.sim.robots.biped import BipedRobot

    _refuse_fixed_base(cfg)
    return BipedRobot(cfg, terrain)


def _biped_defaults(raw: dict) -> dict:
    """What the biped brings beneath the scenario: its joint kinds are its own, so each per-kind
    gain the quadruped defaults as (abad, hip, knee) defaults to the quadruped hip's value for
    every joint (the biped scenarios set the gains of the controllers they run); and a Nao-class
    robot closes its joint loops on the motor boards (local encoder, local driver), so the
    joint-state and command buses are not inside its joint loop: they are off (the IMU still
    reaches the main board over its bus). On, the default 0.3 ms + 1.2 ms in the loop leave the
    hip's 5.7° of phase margin (legsim analyze joint biped --robot biped --joint hip) negative."""
    tables: dict = {"buses": {"joint_state": {"enabled": False}, "command": {"enabled": False}}}
    for key, value in per_kind_values(ControlConfig()):
        if isinstance(value, tuple):
            *path, name = key.split(".")[1:]
            section = tables.setdefault("control", {})
            for part in path:
                section = section.setdefault(part, {})
            section[name] = value[JOINT_KINDS.index("hip")]
    return tables


register_robot("biped", RobotKind(
    "Nao-sized biped, ~5 kg, 12 DOF, ZMP preview walking (scenarios biped, biped_stand, biped_slope, biped_push)",
    _biped_defaults, _build_biped,
))


# -- robot files -----------------------------------------------------------------------------------
def _file_defaults(raw: dict) -> dict:
    try:
        options = RobotFileConfig.model_validate(raw.get("robot_file", {}))
    except ValidationError:
        return {}  # build_config reports it
    return import_robot(raw["robot"]["source"], options).defaults


def _build_file(cfg: Config, terrain):
    from legsim.physics.model.import_file import build_imported_spec
    from legsim.sim.robots.quadruped import QuadrupedRobot

    _refuse_fixed_base(cfg)
    robot = import_robot(cfg.robot.source, cfg.robot_file)
    desc = robot.description(cfg.robot.rotor_inertia * cfg.robot.gear_ratio**2)
    return QuadrupedRobot(desc, build_imported_spec(robot.file, robot.plan, cfg.sim.physics_dt, terrain, desc.armature))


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
