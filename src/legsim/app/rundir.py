"""The run folder ``<out>/<scenario>-<UTC timestamp>/``: config.toml, summary.json,
timeseries.parquet, plots/*.png, report.md (and replay.html for the quadruped loop's runs), status
(and error.txt when the simulation raised).

It is filled in a hidden temporary sibling and renamed into place only when complete, so a run
folder that exists is whole; on any exception the temporary folder is removed."""

import json
import math
import os
import secrets
import shutil
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from legsim.app.biped_plots import has_biped_columns, write_biped_plots
from legsim.app.plots import write_plots
from legsim.app.report_md import write_report
from legsim.app.views import folder_title, write_views
from legsim.core.config import Config
from legsim.core.config_io import to_toml
from legsim.sim.loop import RunOutcome
from legsim.sim.robot_source import runs_quadruped_loop


def save_run(
    out_dir: Path, scenario: str, cfg: Config, outcome: RunOutcome, traceback_text: str | None = None
) -> Path:
    """Write a complete run folder inside ``out_dir`` (created if needed); returns its path.
    ``traceback_text`` (status ``error``) goes to error.txt."""
    return publish(out_dir, folder_name(scenario), lambda tmp: fill_run_folder(tmp, cfg, outcome, traceback_text))


def folder_name(scenario: str) -> str:
    """``<scenario>-<UTC timestamp now>``, e.g. ``default-20261214T172000Z``."""
    return f"{scenario}-{datetime.now(timezone.utc):%Y%m%dT%H%M%SZ}"


def publish(out_dir: Path, name: str, fill: Callable[[Path], None]) -> Path:
    """Call ``fill(tmp)`` on a hidden temporary folder in ``out_dir``, then rename it to ``name``
    (``name-2``, ``name-3`` ... if taken). On any exception the temporary folder is removed."""
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = out_dir / f".{name}.{os.getpid()}-{secrets.token_hex(4)}.tmp"
    tmp.mkdir()
    try:
        fill(tmp)
        return _rename_free(tmp, out_dir, name)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _rename_free(tmp: Path, out_dir: Path, name: str) -> Path:
    """Rename ``tmp`` to the first free ``name``, ``name-2``, ... in ``out_dir``."""
    for n in range(1, 10_000):
        target = out_dir / (name if n == 1 else f"{name}-{n}")
        if target.exists():
            continue
        try:
            tmp.rename(target)
            return target
        except OSError:  # appeared since the check (another run): try the next suffix
            if not target.exists():
                raise
    raise FileExistsError(f"no free run folder name for {out_dir / name}")


def fill_run_folder(folder: Path, cfg: Config, outcome: RunOutcome, traceback_text: str | None) -> None:
    """Write a run's files into an existing ``folder`` (the report and the replay: app/views.py)."""
    (folder / "config.toml").write_text(to_toml(cfg), encoding="utf-8")
    (folder / "summary.json").write_text(summary_json(outcome.summary), encoding="utf-8")
    if traceback_text is not None:
        (folder / "error.txt").write_text(traceback_text, encoding="utf-8")
    if outcome.columns and len(outcome.columns["time_s"]):
        write_timeseries(folder / "timeseries.parquet", outcome.columns)
        if runs_quadruped_loop(cfg):  # plots and replay draw the quadruped loop's signals
            write_plots(folder / "plots", outcome.columns, cfg)
            write_views(folder, outcome.columns, cfg, outcome.summary)
        elif has_biped_columns(outcome.columns):  # the biped loop's: its plots and the report, no replay
            write_biped_plots(folder / "plots", outcome.columns, cfg)
            write_report(folder, outcome.summary, f"legsim run {folder_title(folder)}", replay=False)
    (folder / "status").write_text(outcome.status + "\n", encoding="utf-8")


def summary_json(summary: dict) -> str:
    """summary as JSON (indent 2); NaN and ±inf become null, numpy scalars plain numbers."""
    return json.dumps(_jsonable(summary), indent=2, allow_nan=False) + "\n"


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def write_timeseries(path: Path, columns: dict[str, np.ndarray]) -> None:
    """One parquet column per signal (names carry units), zstd-compressed."""
    table = pa.table({name: pa.array(np.asarray(values)) for name, values in columns.items()})
    pq.write_table(table, path, compression="zstd")
