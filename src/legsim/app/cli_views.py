"""``legsim replay RUN``: rebuild a run folder's replay.html and open it in a browser (when there is
a display; the path is printed either way)."""

import os
import sys
import webbrowser
from pathlib import Path
from typing import Annotated

import typer

from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError

RunArg = Annotated[Path, typer.Argument(help="A run folder written by `legsim run`.")]


def replay_command(run: RunArg, open_browser: Annotated[bool, typer.Option("--open/--no-open",
                   help="Open the page in a browser when a display is available.")] = True) -> int:
    """Rebuild RUN/replay.html from the run's config and time series; open it; print its path."""
    cfg = run_config(run)
    from legsim.app.replay import write_replay
    from legsim.app.run_geometry import run_geometry
    from legsim.app.views import read_run

    columns, _ = read_run(run)
    geo = run_geometry(columns, cfg)
    if not len(geo.t):
        raise LegsimInputError(f"RUN {str(run)!r}: the time series has no finite rows to replay")
    tmp = run / ".replay.html.tmp"
    try:
        write_replay(tmp, geo, columns, cfg, f"legsim run {run.resolve().name}")
        path = tmp.replace(run / "replay.html")
    finally:
        tmp.unlink(missing_ok=True)
    if open_browser and has_display():
        webbrowser.open(path.resolve().as_uri())
    typer.echo(str(path))
    return 0


def run_config(run: Path):
    """The validated Config of a run folder; a LegsimInputError when ``run`` is not one."""
    if not run.is_dir():
        raise LegsimInputError(f"RUN {str(run)!r}: not a folder (expected a run folder written by `legsim run`)")
    for name in ("config.toml", "timeseries.parquet", "summary.json"):
        if not (run / name).is_file():
            raise LegsimInputError(f"RUN {str(run)!r}: not a run folder (no {name})")
    return load_config(str(run / "config.toml"), [], None, None)[1]


def has_display() -> bool:
    """A desktop to show a window on: always on macOS and Windows; on Linux an X or Wayland display."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
