"""What ``legsim analyze joint`` shows and writes: the summary table of a JointAnalysis
(analysis/joint_analysis.py) and its folder (analysis.json, bode.png, step.png)."""

import math
from pathlib import Path

from legsim.analysis.joint_analysis import JointAnalysis
from legsim.app.plots.analysis import write_bode, write_step

GAIN_ROWS = (("kp", "N·m/rad"), ("ki", "N·m/(rad·s^λ)"), ("kd", "N·m·s^μ/rad"), ("lam", "-"), ("mu", "-"))
METRIC_ROWS = (
    ("gain_margin_db", "gain margin", "dB"), ("phase_margin_deg", "phase margin", "deg"),
    ("crossover_hz", "gain crossover", "Hz"), ("phase_crossover_hz", "phase crossover", "Hz"),
    ("rise_time_s", "rise time 10-90 %", "s"), ("settling_time_s", "settling time 2 %", "s"),
    ("overshoot_pct", "overshoot", "%"), ("final_error_pct", "error at the horizon", "%"),
    ("peak_torque_nm", "peak torque", "N·m"),
    ("saturated_s", "time at torque limit", "s"),
)  # fmt: skip


def table(analysis: JointAnalysis) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the summary table: quantity, unit, one column per analysed loop."""
    joint = analysis.cases[0].loop.joint
    summaries = [c.summary() for c in analysis.cases]
    rows = [[name, unit, *(_format(s[key]) for s in summaries)] for key, name, unit in METRIC_ROWS]
    gains = [s["parameters"] if "kp" in s["parameters"] else {} for s in summaries]  # the PID family
    for key, unit in GAIN_ROWS:
        values = [g.get(key) for g in gains]
        if any(v is not None for v in values):
            rows.append([key, unit, *(_format(v[joint] if isinstance(v, list) else v) for v in values)])
    rows += _scan_rows(analysis.report.get("inertia_scan"))
    return ["quantity", "unit", *(c.label for c in analysis.cases)], rows


def _scan_rows(scan: dict | None) -> list[list[str]]:
    """Phase margin and overshoot of the tuned FOPID and the PID with the inertia scaled."""
    if scan is None:
        return []
    rows = []
    for key, name, unit in (("phase_margin_deg", "phase margin", "deg"), ("overshoot_pct", "overshoot", "%")):
        for i, scale in enumerate(scan["inertia_scale"]):
            values = (scan[label][i][key] for label in ("fopid", "pid_same_bandwidth"))
            rows.append([f"{name}, J x {scale:g}", unit, *(_format(v) for v in values)])
    return rows


def fill_analysis_folder(folder: Path, analysis: JointAnalysis, report_json: str) -> None:
    """Write analysis.json (report_json), bode.png and step.png into the existing folder."""
    (folder / "analysis.json").write_text(report_json, encoding="utf-8")
    omega = analysis.omega_rad_s
    write_bode(folder / "bode.png", omega, [(c.label, c.loop.response(omega), c.margins) for c in analysis.cases])
    write_step(folder / "step.png", [(c.label, c.step) for c in analysis.cases])


def _format(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)) and not math.isfinite(value):
        return "none" if math.isnan(value) else "inf"
    return f"{value:.4g}" if isinstance(value, (int, float)) else str(value)
