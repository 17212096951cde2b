"""A replayed log against its twin: the log brought onto the run's time grid, the gap metrics
(analysis/gap.py), comparison.md and the overlay plots of a replay's run folder."""

from pathlib import Path

import numpy as np

from legsim.analysis.gap import Gap, measure_gap
from legsim.app.simreal.log import RobotLog
from legsim.core.layout import RobotLayout

MIN_COMPARED = 3  # samples: a run shorter than this (it failed at once) is not compared


def logged_on(time_s: np.ndarray, log: RobotLog) -> dict[str, np.ndarray]:
    """The log's columns interpolated onto the run's time_s (n,) [s]."""
    return {"time_s": time_s} | {n: np.interp(time_s, log.time_s, v) for n, v in log.columns.items()}


def compare(columns: dict[str, np.ndarray], log: RobotLog, layout: RobotLayout, offset_s: float = 0.0) -> Gap | None:
    """The gap between a run's columns and the log (its signals delayed by offset_s [s]); None
    when the run recorded too little to compare."""
    time_s = np.asarray(columns.get("time_s", ()))
    if len(time_s) < MIN_COMPARED:
        return None
    logged = logged_on(time_s, log.shifted(offset_s) if offset_s else log)
    return measure_gap(time_s, columns, logged, layout.joint_names, layout.legs)


def _optional(value: float | None, unit: str, digits: str = ".3g") -> str:
    return "not logged" if value is None else f"{value:{digits}} {unit}"


def comparison_markdown(gap: Gap | None, log: RobotLog, drive: str, status: str, applied_offset_s: float) -> str:
    """comparison.md: what was replayed, the headline numbers and the per-joint table."""
    lines = ["# Logged vs simulated", "", f"- log: `{log.source}` ({log.duration_s:.3f} s, file rate "
             f"{log.file_rate_hz:.4g} Hz, {len(log.gaps)} gaps)", f"- drive: {drive}; run status: {status}"]  # fmt: skip
    if gap is None:
        return "\n".join(lines + ["", "The run recorded too little to compare."]) + "\n"
    lines += [
        f"- joint RMSE over every joint: {gap.joint_rmse_rad:.4g} rad",
        f"- time offset (simulation behind the log, cross-correlation): {1e3 * gap.offset_s:.2f} ms"
        + (f" (log shifted by {1e3 * applied_offset_s:.2f} ms before comparing)" if applied_offset_s else ""),
        f"- ground-reaction-force error: {_optional(gap.grf_error_pct, '%')}",
        f"- tip-over (largest tilt) angle error: {_optional(gap.tip_over_error_deg, 'deg')}",
        "", "| signal | RMSE | max error | Fréchet | DTW |", "| --- | --- | --- | --- | --- |",
    ]  # fmt: skip
    for name, g in {**gap.joints, **gap.trunk}.items():
        lines.append(f"| {name} | {g.rmse:.4g} | {g.max_abs:.4g} | {g.frechet:.4g} | {g.dtw:.4g} |")
    lines += ["", "Angles in rad; Fréchet on the (time [s], value) curves; DTW the root of the summed squared "
              "differences along the warping path (dtaidistance); nan: those libraries are not installed "
              "(pip install 'legsim[simreal]').", "",
              "![joints](plots/overlay_joints.png)"]  # fmt: skip
    if gap.trunk:
        lines.append("![attitude](plots/overlay_attitude.png)")
    if gap.grf_error_pct is not None:
        lines.append("![feet](plots/overlay_feet.png)")
    return "\n".join(lines) + "\n"


def gap_summary(gap: Gap | None) -> dict:
    """The headline numbers for a JSON summary."""
    if gap is None:
        return {}
    return {"joint_rmse_rad": gap.joint_rmse_rad, "offset_s": gap.offset_s, "grf_error_pct": gap.grf_error_pct,
            "tip_over_error_deg": gap.tip_over_error_deg,
            "joints": {j: vars(g) for j, g in gap.joints.items()}, "trunk": {n: vars(g) for n, g in gap.trunk.items()}}


def comparison_writer(log: RobotLog, layout: RobotLayout, drive: str, status: str, columns, offset_s: float):
    """A run folder's extra writer (app/output/rundir.save_run): comparison.md, comparison.json
    and plots/overlay_*.png."""
    from legsim.app.output.rundir import summary_json
    from legsim.app.plots.overlay import write_overlays

    def write(folder: Path, steps) -> None:
        gap = compare(columns, log, layout, offset_s)
        steps.run("comparison.md", lambda: (folder / "comparison.md").write_text(
            comparison_markdown(gap, log, drive, status, offset_s), encoding="utf-8"))  # fmt: skip
        steps.run("comparison.json", lambda: (folder / "comparison.json").write_text(
            summary_json(gap_summary(gap)), encoding="utf-8"))  # fmt: skip
        if gap is not None:
            logged = logged_on(np.asarray(columns["time_s"]), log.shifted(offset_s) if offset_s else log)
            steps.run("plots/overlay_*.png", write_overlays, folder / "plots", columns, logged, layout)

    return write
