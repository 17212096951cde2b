"""A robot log in legsim's terms: its file read (app/simreal/log_files.py), its columns mapped onto
legsim's names and units (app/simreal/column_map.py), checked, and resampled onto a uniform grid
at the control rate from t = 0.

Checks (each a LegsimInputError, one line): the time column exists, is finite and strictly
increasing with at least MIN_ROWS rows; every joint angle ``<joint>_q_rad`` of the robot is there;
no joint angle or mapped column has a run of missing values (NaN) longer than MAX_NAN_RUN_S (a
legsim-named column the map does not name is left out then: legsim logs NaN where a signal has no
value, e.g. a planner without a COM reference). Shorter NaN runs are bridged by the interpolation and counted; holes in time longer than
GAP_FACTOR × the median sample period are gaps, reported and bridged the same way.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from legsim.app.simreal.column_map import DEFAULT_TIME, ColumnMap, ColumnSpec, read_column_map
from legsim.app.simreal.log_files import Stream, read_streams
from legsim.core.errors import LegsimInputError
from legsim.core.layout import RobotLayout
from legsim.sim.recorder import column_names

MIN_ROWS = 3
MAX_NAN_RUN_S = 0.05  # [s] a longer run of missing values in a signal is refused
GAP_FACTOR = 2.5  # a sample period this many times the median is a gap


@dataclass
class RobotLog:
    """time_s: (n,) [s], uniform at the control period from 0; columns: legsim name -> (n,) in
    legsim's units; source: the file; file_rate_hz: its median sample rate; gaps: (start, end)
    [s] holes in its time; nan_filled: column -> samples bridged."""

    time_s: np.ndarray
    columns: dict[str, np.ndarray]
    source: str
    file_rate_hz: float
    gaps: list[tuple[float, float]] = field(default_factory=list)
    nan_filled: dict[str, int] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1])

    def has(self, *names: str) -> bool:
        return all(n in self.columns for n in names)

    def joint_matrix(self, layout: RobotLayout, signal: str) -> np.ndarray:
        """(n, n_joints) of ``<joint>_<signal>`` (e.g. q_rad), in the layout's joint order."""
        return np.column_stack([self.columns[f"{j}_{signal}"] for j in layout.joint_names])

    def window(self, start: int, stop: int) -> "RobotLog":
        """Samples start..stop (inclusive), their time from 0."""
        t = self.time_s[start:stop + 1]
        return RobotLog(t - t[0], {n: v[start:stop + 1] for n, v in self.columns.items()}, self.source,
                        self.file_rate_hz)  # fmt: skip

    def shifted(self, offset_s: float) -> "RobotLog":
        """The same log with its signals delayed by ``offset_s`` [s] (x(t - offset)), held at the ends."""
        t = self.time_s
        columns = {n: np.interp(t - offset_s, t, v) for n, v in self.columns.items()}
        return RobotLog(t, columns, self.source, self.file_rate_hz, self.gaps, self.nan_filled)


def load_log(path: Path, layout: RobotLayout, control_dt_s: float, column_map: Path | None = None) -> RobotLog:
    """Read, map, check and resample the log at ``path`` for a robot of ``layout`` onto the
    control grid (``control_dt_s`` [s]). Raises LegsimInputError for a bad log or map."""
    where = f"log {str(path)!r}"
    known = set(column_names(layout))
    cmap = read_column_map(column_map, known) if column_map is not None else ColumnMap()
    streams = read_streams(path)
    bag = streams[0].time is not None
    raw = {}  # legsim name -> (time [s], values)
    for name, spec in _wanted(streams, cmap, known).items():
        stream = _stream_of(streams, spec.source, where, name)
        time_s = stream.time if bag else _table_time(stream, cmap, where)
        raw[name] = (time_s, spec.convert(stream.columns[spec.source]))
    missing = [f"{j}_q_rad" for j in layout.joint_names if f"{j}_q_rad" not in raw]
    if missing:
        raise LegsimInputError(f"{where}: missing the joint angle column{'s' if len(missing) > 1 else ''} "
                               f"{', '.join(missing[:4])}{' …' if len(missing) > 4 else ''}; name them as legsim "
                               "does or map them with --columns MAP.toml")  # fmt: skip
    reference_time = raw[f"{layout.joint_names[0]}_q_rad"][0]
    t0, t_end = float(reference_time[0]), float(reference_time[-1])
    grid = np.arange(0.0, t_end - t0 + 1e-9, control_dt_s)
    columns, nan_filled = {}, {}
    for name, (time_s, values) in raw.items():
        strict = name in cmap.specs() or name.endswith("_q_rad")
        if not strict and _longest_nan_run_s(time_s, np.isfinite(values)) > MAX_NAN_RUN_S:
            continue  # a signal the file does not really hold (NaN where it has no value): left out
        columns[name], bridged = _resample(time_s - t0, values, grid, where, name)
        if bridged:
            nan_filled[name] = bridged
    steps = np.diff(reference_time)
    median = float(np.median(steps))
    gaps = [(float(a - t0), float(b - t0)) for a, b, s in zip(reference_time, reference_time[1:], steps)
            if s > GAP_FACTOR * median]  # fmt: skip
    return RobotLog(grid, columns, str(path), 1.0 / median, gaps, nan_filled)


def _wanted(streams: list[Stream], cmap: ColumnMap, known: set[str]) -> dict[str, ColumnSpec]:
    """legsim name -> its spec: the map's, and the file's legsim-named columns the map leaves."""
    specs = dict(cmap.specs())
    for stream in streams:
        for name in stream.columns:
            if name in known and name not in specs:
                specs[name] = ColumnSpec(name)
    return specs


def _stream_of(streams: list[Stream], source: str, where: str, name: str) -> Stream:
    for stream in streams:
        if source in stream.columns:
            return stream
    names = sorted({n for s in streams for n in s.columns})
    raise LegsimInputError(f"{where}: no column {source!r} (mapped onto {name}); the file has "
                           f"{', '.join(names[:6])}{' …' if len(names) > 6 else ''}")  # fmt: skip


def _table_time(stream: Stream, cmap: ColumnMap, where: str) -> np.ndarray:
    """A table's time column [s], checked: present, finite, strictly increasing, MIN_ROWS rows."""
    if cmap.time not in stream.columns:
        hint = "" if cmap.time != DEFAULT_TIME else "; name another with log.time in a column map"
        raise LegsimInputError(f"{where}: no time column {cmap.time!r}{hint}")
    time_s = stream.columns[cmap.time] * cmap.time_factor
    check_time(time_s, where)
    return time_s


def check_time(time_s: np.ndarray, where: str) -> None:
    if len(time_s) < MIN_ROWS:
        raise LegsimInputError(f"{where}: {len(time_s)} rows; a log needs at least {MIN_ROWS}")
    if not np.all(np.isfinite(time_s)):
        raise LegsimInputError(f"{where}: the time column has missing or infinite values (row "
                               f"{int(np.flatnonzero(~np.isfinite(time_s))[0])})")  # fmt: skip
    back = np.flatnonzero(np.diff(time_s) <= 0)
    if len(back):
        i = int(back[0])
        raise LegsimInputError(f"{where}: time is not increasing at row {i + 1} ({time_s[i]:g} s then "
                               f"{time_s[i + 1]:g} s); sort the log or fix its clock")  # fmt: skip


def _resample(time_s: np.ndarray, values: np.ndarray, grid: np.ndarray, where: str, name: str) -> tuple[np.ndarray, int]:
    """values (n,) at time_s onto grid, linearly; (resampled, NaN samples bridged)."""
    if len(time_s) != len(values):
        raise LegsimInputError(f"{where}: {name} has {len(values)} values for {len(time_s)} times")
    check_time(time_s, f"{where} ({name})")
    finite = np.isfinite(values)
    longest_s = _longest_nan_run_s(time_s, finite)
    if longest_s > MAX_NAN_RUN_S:
        raise LegsimInputError(f"{where}: {name} is missing for {longest_s:.3g} s in a row; at most "
                               f"{MAX_NAN_RUN_S:g} s is bridged")  # fmt: skip
    return np.interp(grid, time_s[finite], values[finite]), int(np.count_nonzero(~finite))


def _longest_nan_run_s(time_s: np.ndarray, finite: np.ndarray) -> float:
    """The longest stretch of time [s] a NaN run leaves without a value: from the finite sample
    before it to the one after it (the log's ends where there is none)."""
    if finite.all():
        return 0.0
    if not finite.any():
        return float("inf")
    edges = np.diff(np.concatenate(([1], finite.astype(np.int8), [1])))
    starts, ends = np.flatnonzero(edges == -1), np.flatnonzero(edges == 1)  # NaN runs [start, end)
    before = time_s[np.maximum(starts - 1, 0)]
    after = time_s[np.minimum(ends, len(time_s) - 1)]
    return float(np.max(after - before))
