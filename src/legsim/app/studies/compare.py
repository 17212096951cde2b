"""``legsim compare``: one scenario and seed, several joint controllers, one comparison folder.

``<out>/compare-<scenario>-<UTC timestamp>/`` holds comparison.md and comparison.csv (one row per
controller), plots/*.png overlays, and each controller's complete run folder under its name. The
folder is filled in a hidden temporary sibling and renamed into place when complete; a writer that
raises is recorded in error.txt and costs only its own file.
"""

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from legsim.app.output.tracked_joints import tracked_joints
from legsim.app.plots.compare import write_overlay_plots
from legsim.app.output.rundir import SavedRun, fill_run_folder, folder_name, publish
from legsim.app.output.write_steps import ERROR_FILE, WriteSteps, failure_text
from legsim.core.config import Config
from legsim.core.config.control import CONTROLLERS
from legsim.core.errors import LegsimInputError
from legsim.sim.loop import RunOutcome
from legsim.core.layout import layout_of

# (column title, summary key, scale, format); scale turns fractions into percent
COLUMNS = (
    ("status", "status", None, ""),
    ("speed [m/s]", "mean_speed_mps", 1.0, ".3f"),
    ("roll RMS [deg]", "roll_rms_deg", 1.0, ".2f"),
    ("pitch RMS [deg]", "pitch_rms_deg", 1.0, ".2f"),
    ("joint RMSE [rad]", "joint_rmse_rad", 1.0, ".4f"),
    ("energy [J]", "energy_J", 1.0, ".0f"),
    ("CoT [-]", "cost_of_transport", 1.0, ".2f"),
    ("peak torque [N·m]", "peak_torque_cmd_Nm", 1.0, ".1f"),
    ("torque saturation [%]", "torque_saturation_frac", 100.0, ".2f"),
    ("torque TV [N·m/s]", "torque_variation_Nm_per_s", 1.0, ".1f"),
)


@dataclass
class ControllerRun:
    """One controller's config and outcome (traceback text when it crashed)."""

    controller: str
    cfg: Config
    outcome: RunOutcome
    traceback: str | None = None


def parse_controllers(text: str) -> list[str]:
    """``"pid,smc"`` -> ["pid", "smc"]; unknown or repeated names are a LegsimInputError."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    allowed = ", ".join(CONTROLLERS)
    if not names:
        raise LegsimInputError(f"--controllers {text!r}: expected a comma-separated list from: {allowed}")
    for name in names:
        if name not in CONTROLLERS:
            raise LegsimInputError(f"--controllers: unknown controller {name!r}; allowed: {allowed}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise LegsimInputError(f"--controllers: {', '.join(repeated)} listed twice")
    return names


def table_rows(runs: list[ControllerRun]) -> list[list[str]]:
    """One row per controller: its name and the formatted COLUMNS values ("" when null)."""
    rows = []
    for run in runs:
        row = [run.controller]
        for _, key, scale, fmt in COLUMNS:
            value = run.outcome.summary.get(key)
            row.append("" if value is None else (str(value) if scale is None else format(value * scale, fmt)))
        rows.append(row)
    return rows


def header() -> list[str]:
    return ["controller", *(title for title, *_ in COLUMNS)]


def markdown_table(runs: list[ControllerRun], scenario: str, seed: int) -> str:
    lines = [f"# Controller comparison: scenario `{scenario}`, seed {seed}", ""]
    lines.append("| " + " | ".join(header()) + " |")
    lines.append("|" + "---|" * len(header()))
    lines += ["| " + " | ".join(row) + " |" for row in table_rows(runs)]
    lines += ["", "Metrics as in summary.json of each run folder; torque TV is the mean |dτ_cmd/dt| per joint."]
    return "\n".join(lines) + "\n"


def csv_table(runs: list[ControllerRun]) -> str:
    """Raw (unformatted) summary values, one row per controller."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["controller", *(key for _, key, *_ in COLUMNS)])
    for run in runs:
        writer.writerow([run.controller, *(_raw(run.outcome.summary.get(key)) for _, key, *_ in COLUMNS)])
    return buffer.getvalue()


def save_comparison(out_dir: Path, scenario: str, runs: list[ControllerRun]) -> SavedRun:
    """Write the comparison folder; each file a step (app/output/write_steps.py): a writer that raises
    is recorded in the folder's error.txt (and in its run folder's) and the others still run.
    The returned status is ``error`` when a writer failed, else ``ok``."""
    steps = WriteSteps()

    def fill(folder: Path) -> None:
        seed = runs[0].cfg.sim.seed
        steps.run("comparison.md", lambda: (folder / "comparison.md").write_text(markdown_table(runs, scenario, seed),
                                                                                 encoding="utf-8"))  # fmt: skip
        steps.run("comparison.csv", lambda: (folder / "comparison.csv").write_text(csv_table(runs), encoding="utf-8"))
        for run in runs:
            (folder / run.controller).mkdir()
            run_steps = WriteSteps(prefix=f"{run.controller}/")
            fill_run_folder(folder / run.controller, run.cfg, run.outcome, run.traceback, run_steps)
            steps.failures += run_steps.failures
        overlays = {r.controller: r.outcome.columns for r in runs}
        layout = layout_of(runs[0].cfg.robot.source)
        steps.run("overlay plots/*.png", write_overlay_plots, folder / "plots", overlays, tracked_joints(layout))
        if steps.failures:
            (folder / ERROR_FILE).write_text(failure_text(steps.failures), encoding="utf-8")

    folder = publish(out_dir, "compare-" + folder_name(scenario), fill)
    return SavedRun(folder, "error" if steps.failures else "ok", steps.failures)


def _raw(value) -> str:
    return "" if value is None else str(value)
