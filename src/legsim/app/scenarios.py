"""Scenarios: the built-in TOML overlays shipped in ``legsim/scenarios/`` or a user's TOML file, and
the resolved run config: defaults <- robot (``robot.source``: sim/robots/registry.py) <- scenario <-
``--set`` overrides <- ``--seed`` <- ``--duration``."""

import os
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path

from legsim.core.config import Config
from legsim.core.config.io import (
    apply_override,
    build_config,
    parse_override,
    parse_toml,
)
from legsim.core.errors import LegsimInputError, clip
from legsim.sim.robots.registry import robot_defaults

BUILTIN_DIR = files("legsim") / "scenarios"


def builtin_scenarios() -> dict[str, str]:
    """Built-in scenario name -> its one-line description, sorted by name."""
    return {
        name: str(_read_toml(entry, f"{name}.toml").get("description", ""))
        for name, entry in _builtins()
    }


def load_config(
    scenario: str, sets: list[str], seed: int | None, duration: float | None
) -> tuple[str, Config]:
    """Resolve a scenario name or TOML path plus CLI overrides into (scenario name, validated Config).

    seed: sim.seed if given; duration: sim.duration_s [s] if given. Raises LegsimInputError."""
    name, raw = read_scenario(scenario)
    for assignment in sets:
        apply_override(raw, *parse_override(assignment))
    if seed is not None:
        apply_override(raw, "sim.seed", seed)
    if duration is not None:
        apply_override(raw, "sim.duration_s", duration)
    return name, build_robot_config(raw)


def build_robot_config(raw: dict) -> Config:
    """The validated Config of a raw table with the defaults its robot brings laid under it
    (defaults <- robot <- table; sim/robots/registry.py). Raises LegsimInputError."""
    return build_config(merge_tables(robot_defaults(raw), raw))


def merge_tables(base: dict, over: dict) -> dict:
    """``over`` laid on ``base``, table by table (values of ``over`` win)."""
    out = dict(base)
    for key, value in over.items():
        out[key] = merge_tables(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def read_scenario(scenario: str) -> tuple[str, dict]:
    """(name, raw table) of a built-in scenario name or a path to a TOML file (name = file stem)."""
    builtins = dict(_builtins())
    if scenario in builtins:
        return scenario, _read_toml(builtins[scenario], f"{scenario}.toml")
    path = Path(scenario)
    try:
        kind = "folder" if path.is_dir() else "file" if path.exists() else None
    except OSError as err:  # a name too long for the file system
        raise LegsimInputError(f"scenario {clip(repr(scenario))}: {err.strerror}") from None
    if kind == "folder":
        raise LegsimInputError(f"scenario {scenario!r} is a folder; expected a built-in name or a .toml file")
    if kind == "file" and path.suffix.lower() != ".toml":
        raise LegsimInputError(f"scenario file {scenario!r}: expected a .toml file (TOML text)")
    if kind == "file":
        return path.stem, _read_toml(path, scenario)
    choices = f"built-in scenarios are {', '.join(builtins)}"
    if path.suffix == ".toml" or os.sep in scenario or "/" in scenario:
        raise LegsimInputError(f"scenario file {scenario!r} not found; {choices}")
    raise LegsimInputError(f"unknown scenario {scenario!r}: {choices}, or give a path to a .toml file")


def _builtins() -> list[tuple[str, Traversable]]:
    entries = [entry for entry in BUILTIN_DIR.iterdir() if entry.name.endswith(".toml")]
    return sorted((entry.name.removesuffix(".toml"), entry) for entry in entries)


def _read_toml(source: Traversable | Path, label: str) -> dict:
    """Parse a TOML file; unreadable, non-UTF-8 or malformed files raise LegsimInputError."""
    try:
        data = source.read_bytes()
    except OSError as err:
        raise LegsimInputError(f"{label}: cannot read scenario file: {err.strerror or err}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise LegsimInputError(f"{label}: not UTF-8 text (byte {err.start}: {err.reason})") from None
    return parse_toml(text, label)
