"""A run folder read back for looking at it again: its validated config, and the columns the
replay and the video draw. Anything that is not such a folder is a LegsimInputError naming RUN."""

from pathlib import Path

from legsim.app.output.geometry import geometry_columns, qpos_rows
from legsim.app.output.views import read_run
from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError


def run_config(run: Path):
    """The validated Config of a run folder; a LegsimInputError when ``run`` is not one."""
    if not run.is_dir():
        raise LegsimInputError(f"RUN {str(run)!r}: not a folder (expected a run folder written by `legsim run`)")
    for name in ("config.toml", "timeseries.parquet", "summary.json"):
        if not (run / name).is_file():
            raise LegsimInputError(f"RUN {str(run)!r}: not a run folder (no {name})")
    return load_config(str(run / "config.toml"), [], None, None)[1]


def read_quadruped_run(run: Path):
    """(Config, columns) of a quadruped run folder that the replay and the video can draw; a
    LegsimInputError when it is none (not a run folder, a file of it unreadable, a biped run,
    no finite row)."""
    cfg = run_config(run)
    from legsim.core.layout import QUADRUPED, layout_of

    if layout_of(cfg.robot.source) is not QUADRUPED:
        raise LegsimInputError(f"RUN {str(run)!r}: a {cfg.robot.source} run; the replay and the video draw "
                               "quadruped runs only (see its plots/ and report.md)")  # fmt: skip
    columns, _ = read_run(run, geometry_columns())
    if not qpos_rows(columns)[0].any():
        raise LegsimInputError(f"RUN {str(run)!r}: the time series has no finite rows to replay")
    return cfg, columns
