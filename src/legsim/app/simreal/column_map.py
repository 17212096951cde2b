"""The column map of a robot log: which column of the file holds which legsim signal, in what unit,
with what sign and offset (a TOML file, ``[log]`` and ``[log.columns]``).

    [log]
    time = "stamp"            # the file's time column (default time_s; a bag's: its log time)
    time_unit = "ms"          # s, ms, us or ns
    [log.columns]
    FL_hip_q_rad = "motor_state.1.q"                                   # same unit, sign +1
    FR_knee_q_rad = { source = "q_fr_knee", unit = "deg", sign = -1, offset = 0.0 }

A legsim value is ``sign * (file value * unit factor) + offset`` (offset in the legsim unit). A
legsim column's unit is its name's last part (``_rad``, ``_radps``, ``_Nm``, ``_N``, ``_m``, ...);
a unit of another quantity is refused. Columns the map does not name pass through when the file
names them as legsim does (a legsim run's timeseries.parquet needs no map). A bag's sources are
``<topic>.<field path>``, e.g. ``/joint_states.position.0`` or ``/imu.angular_velocity.x``.
"""

import math
from dataclasses import dataclass
from pathlib import Path

from legsim.core.config.io import parse_toml
from legsim.core.errors import LegsimInputError

GRAVITY_G = 9.80665  # [m/s²] one standard g
# legsim's unit (a column name's last part) -> the units a map may give for it, with their factor
UNITS: dict[str, dict[str, float]] = {
    "rad": {"rad": 1.0, "deg": math.pi / 180.0},
    "radps": {"rad/s": 1.0, "radps": 1.0, "deg/s": math.pi / 180.0, "rpm": 2.0 * math.pi / 60.0},
    "Nm": {"N*m": 1.0, "Nm": 1.0, "mN*m": 1e-3},
    "N": {"N": 1.0, "kgf": GRAVITY_G},
    "m": {"m": 1.0, "mm": 1e-3, "cm": 1e-2},
    "mps": {"m/s": 1.0, "mps": 1.0},
    "mps2": {"m/s^2": 1.0, "mps2": 1.0, "g": GRAVITY_G},
    "A": {"A": 1.0, "mA": 1e-3},
    "V": {"V": 1.0, "mV": 1e-3},
}
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
DEFAULT_TIME = "time_s"
COLUMN_KEYS = {"source", "unit", "sign", "offset"}


@dataclass(frozen=True)
class ColumnSpec:
    """source: the file's column; factor: its unit's factor to legsim's; sign ±1; offset in legsim's unit."""

    source: str
    factor: float = 1.0
    sign: float = 1.0
    offset: float = 0.0

    def convert(self, values):
        return self.sign * (values * self.factor) + self.offset


@dataclass(frozen=True)
class ColumnMap:
    """time: the file's time column and its unit factor to s; columns: legsim name -> ColumnSpec."""

    time: str = DEFAULT_TIME
    time_factor: float = 1.0
    columns: dict[str, ColumnSpec] | None = None

    def specs(self) -> dict[str, ColumnSpec]:
        return self.columns or {}


def legsim_unit(name: str) -> str:
    """The unit part of a legsim column name ('' for a unitless one: contact, stance_planned, cond_M)."""
    suffix = name.rsplit("_", 1)[-1]
    return suffix if suffix in UNITS else ""


def read_column_map(path: Path, known: set[str]) -> ColumnMap:
    """The map in TOML file ``path``; ``known``: the legsim column names it may map onto."""
    where = f"column map {str(path)!r}"
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise LegsimInputError(f"{where}: cannot read it ({getattr(err, 'strerror', None) or err})") from None
    table = parse_toml(text, where)
    log = table.get("log")
    if set(table) - {"log"} or not isinstance(log, dict):
        raise LegsimInputError(f"{where}: expected one [log] table (with time, time_unit and [log.columns])")
    unknown = set(log) - {"time", "time_unit", "columns"}
    if unknown:
        raise LegsimInputError(f"{where}: unknown key log.{sorted(unknown)[0]}; allowed: time, time_unit, columns")
    time_unit = log.get("time_unit", "s")
    if time_unit not in TIME_UNITS:
        raise LegsimInputError(f"{where}: log.time_unit = {time_unit!r}; allowed: {', '.join(TIME_UNITS)}")
    time = log.get("time", DEFAULT_TIME)
    if not isinstance(time, str) or not time:
        raise LegsimInputError(f"{where}: log.time must name the file's time column")
    columns = log.get("columns", {})
    if not isinstance(columns, dict):
        raise LegsimInputError(f"{where}: log.columns must be a table of legsim name = source column")
    specs = {name: _column_spec(where, name, value, known) for name, value in columns.items()}
    return ColumnMap(time, TIME_UNITS[time_unit], specs)


def _column_spec(where: str, name: str, value, known: set[str]) -> ColumnSpec:
    if name not in known:
        raise LegsimInputError(f"{where}: log.columns.{name} is not a legsim column (e.g. FL_hip_q_rad, "
                               "FL_hip_tau_Nm, base_roll_rad; docs/run-folder.md lists them)")  # fmt: skip
    if isinstance(value, str):
        value = {"source": value}
    if not isinstance(value, dict) or not isinstance(value.get("source"), str) or set(value) - COLUMN_KEYS:
        raise LegsimInputError(f"{where}: log.columns.{name} must be a column name or a table with source and "
                               "optionally unit, sign (1 or -1), offset")  # fmt: skip
    unit, allowed = legsim_unit(name), UNITS.get(legsim_unit(name), {"-": 1.0})
    given = value.get("unit", next(iter(allowed)))
    if given not in allowed:
        raise LegsimInputError(f"{where}: log.columns.{name} has unit {given!r}, but {name} is in {unit or '-'}; "
                               f"allowed: {', '.join(allowed)}")  # fmt: skip
    sign, offset = value.get("sign", 1), value.get("offset", 0.0)
    if sign not in (1, -1) or isinstance(sign, bool):
        raise LegsimInputError(f"{where}: log.columns.{name}.sign = {sign!r}; allowed: 1 or -1")
    if isinstance(offset, bool) or not isinstance(offset, (int, float)) or not math.isfinite(offset):
        raise LegsimInputError(f"{where}: log.columns.{name}.offset = {offset!r}: expected a finite number")
    return ColumnSpec(value["source"], allowed[given], float(sign), float(offset))
