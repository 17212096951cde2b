"""What a run folder gets beside its data for looking at it: the geometry plots, report.md and
replay.html, all from one recomputation of the run's geometry (app/run_geometry.py)."""

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from legsim.app.plots_geometry import write_geometry_plots
from legsim.app.replay import write_replay
from legsim.app.report_md import write_report
from legsim.app.run_geometry import run_geometry
from legsim.core.config import Config


def write_views(folder: Path, columns: dict[str, np.ndarray], cfg: Config, summary: dict) -> None:
    """Write plots/{feet_3d,support,joint_error}.png, report.md and replay.html into ``folder``
    (plots/ of app/plots.py already written)."""
    geo = run_geometry(columns, cfg)
    title = f"legsim run {folder_title(folder)}"
    if len(geo.t):
        write_geometry_plots(folder / "plots", geo, columns)
        write_replay(folder / "replay.html", geo, columns, cfg, title)
    write_report(folder, summary, title)


def folder_title(folder: Path) -> str:
    """The run folder's name without the hidden temporary wrapping (``.<name>.<pid>-<hex>.tmp``)."""
    name = folder.name
    return name[1:].rsplit(".", 2)[0] if name.startswith(".") and name.endswith(".tmp") else name


def read_run(folder: Path) -> tuple[dict[str, np.ndarray], dict]:
    """(columns of timeseries.parquet, summary.json) of a run folder."""
    table = pq.read_table(folder / "timeseries.parquet")
    columns = {name: table.column(name).to_numpy() for name in table.column_names}
    return columns, json.loads((folder / "summary.json").read_text(encoding="utf-8"))
