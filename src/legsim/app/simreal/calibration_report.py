"""The folder ``legsim calibrate`` writes: calibrated.toml (the scenario with the calibrated values,
loadable by ``legsim run``), calibration.json, report.md (parameters with their 95 % intervals,
the correlation matrix, the identifiability warnings, before/after gap metrics per log and on the
held-out validation log) and plots/ (logged vs simulated before and after, per log)."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from legsim.analysis.gap import Gap
from legsim.app.simreal.calibrate import Z95, Fit, Parameter
from legsim.app.simreal.log import RobotLog


@dataclass
class LogCheck:
    """One log replayed with the start and the calibrated values: role (fit / validation), the
    log, the two runs' columns and gaps."""

    role: str
    log: RobotLog
    before: dict[str, np.ndarray]
    after: dict[str, np.ndarray]
    gap_before: Gap | None
    gap_after: Gap | None


def calibration_json(fit: Fit, params: list[Parameter], checks: list[LogCheck]) -> dict:
    rows = {p.key: {"start": p.start, "value": fit.values[p.key], "sigma": fit.sigma[p.key],
                    "ci95": [fit.values[p.key] - Z95 * fit.sigma[p.key], fit.values[p.key] + Z95 * fit.sigma[p.key]],
                    "bounds": [p.lower, p.upper]} for p in params}  # fmt: skip
    metrics = [{"role": c.role, "log": c.log.source, "joint_rmse_before_rad": _rmse(c.gap_before),
                "joint_rmse_after_rad": _rmse(c.gap_after)} for c in checks]  # fmt: skip
    return {"parameters": rows, "correlation": fit.correlation.tolist(), "warnings": fit.warnings,
            "cost_start": fit.cost_start, "cost": fit.cost, "evaluations": fit.evaluations, "solver": fit.status,
            "logs": metrics}  # fmt: skip


def _rmse(gap: Gap | None) -> float | None:
    return None if gap is None else gap.joint_rmse_rad


def report_markdown(fit: Fit, params: list[Parameter], checks: list[LogCheck], signals: list[str]) -> str:
    lines = ["# Calibration", "", f"Fitted signals: {', '.join(signals)}; ½‖r‖² {fit.cost_start:.4g} → {fit.cost:.4g} "
             f"in {fit.evaluations} runs ({fit.status}).", "",
             "| parameter | start | calibrated | σ | 95 % interval | bounds |", "| --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for p in params:
        value, sd = fit.values[p.key], fit.sigma[p.key]
        lines.append(f"| `{p.key}` | {p.start:.5g} | {value:.5g} | {sd:.3g} | {value - Z95 * sd:.5g} … "
                     f"{value + Z95 * sd:.5g} | {p.lower:.4g} … {p.upper:.4g} |")  # fmt: skip
    lines += ["", "## Identifiability", ""]
    lines += [f"- **{w}**" for w in fit.warnings] or ["- every parameter is determined by the logs (no correlation "
                                                      "above 0.95, every σ below half its value)"]  # fmt: skip
    keys = [p.key for p in params]
    lines += ["", "Correlation matrix:", "", "| | " + " | ".join(f"`{k}`" for k in keys) + " |",
              "| --- " * (len(keys) + 1) + "|"]  # fmt: skip
    for key, row in zip(keys, fit.correlation):
        lines.append(f"| `{key}` | " + " | ".join(f"{c:+.3f}" for c in row) + " |")
    lines += ["", "## Logged vs simulated", "", "| log | role | joint RMSE before [rad] | after [rad] | ratio |",
              "| --- | --- | --- | --- | --- |"]  # fmt: skip
    for check in checks:
        before, after = _rmse(check.gap_before), _rmse(check.gap_after)
        ratio = f"{before / after:.3g}×" if before and after else "–"
        lines.append(f"| `{Path(check.log.source).name}` | {check.role} | {_num(before)} | {_num(after)} | {ratio} |")
    for i, check in enumerate(checks):
        lines += ["", f"![{check.role} {i} after](plots/{i}_after/overlay_joints.png)"]
    return "\n".join(lines) + "\n"


def _num(value: float | None) -> str:
    return "–" if value is None else f"{value:.4g}"
