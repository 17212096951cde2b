"""PNG plots of a campaign: metric vs parameter (sweeps), survival vs fault with its confidence
interval (fault campaigns), objective per trial and the Pareto front (tuning).

Drawn on matplotlib's Agg canvas (no pyplot). Runs that fell are drawn in red, failed runs not at all."""

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

DPI = 100
SWEEP_METRICS = (("distance_m", "distance [m]"), ("cost_of_transport", "cost of transport [-]"),
                 ("joint_rmse_rad", "joint tracking RMSE [rad]"))


def metric_vs_parameter(path: Path, rows: list[dict], key: str) -> Path:
    """One panel per SWEEP_METRICS entry: metric against parameter ``key`` over all runs."""
    fig = Figure(figsize=(11, 3.6), dpi=DPI)
    for i, (metric, label) in enumerate(SWEEP_METRICS):
        ax = fig.add_subplot(1, len(SWEEP_METRICS), i + 1)
        for fell, colour, name in ((False, "tab:blue", "stayed up"), (True, "tab:red", "fell")):
            pts = [(r[key], r[metric]) for r in rows if _number(r.get(key)) and _number(r.get(metric))
                   and (r["status"] == "fell") == fell]
            if pts:
                ax.plot(*zip(*pts), "o", color=colour, alpha=0.7, label=name)
        ax.set_xlabel(key)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.axes[0].legend(loc="best", fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def survival_by_fault(path: Path, table: list[dict]) -> Path:
    """Survival rate per fault kind with its Wilson 95 % interval as error bars."""
    fig = Figure(figsize=(9, 4), dpi=DPI)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(len(table))
    rate = np.array([t["survival"] for t in table])
    low, high = np.array([t["ci_low"] for t in table]), np.array([t["ci_high"] for t in table])
    ax.bar(x, rate, color="tab:blue", alpha=0.7)
    ax.errorbar(x, rate, yerr=[rate - low, high - rate], fmt="none", ecolor="k", capsize=4)
    ax.set_xticks(x, [t["fault.kind"] for t in table], rotation=30, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("survival rate (95 % Wilson interval)")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def survival_matrix(path: Path, table: list[dict], controllers: list[str], scenarios: list[str],
                    kinds: list[str]) -> Path:
    """Heatmap of a stress matrix: one row per (scenario, controller), one column per fault kind,
    colour = survival rate, text = rate and its Wilson 95 % interval (blank: no counted run)."""
    cells = {(t["scenario"], t["control.joint"], t["fault.kind"]): t for t in table if "survival" in t}
    labels = [(s, c) for s in scenarios for c in controllers]
    rate = np.full((len(labels), len(kinds)), np.nan)
    fig = Figure(figsize=(1.6 * len(kinds) + 3.0, 0.55 * len(labels) + 1.6), dpi=DPI)
    ax = fig.add_subplot(1, 1, 1)
    for i, (scenario, controller) in enumerate(labels):
        for j, kind in enumerate(kinds):
            cell = cells.get((scenario, controller, kind))
            if cell is not None:
                rate[i, j] = cell["survival"]
                ax.text(j, i, f"{cell['survival']:.0%}\n{cell['ci_low']:.0%}–{cell['ci_high']:.0%}", ha="center",
                        va="center", fontsize=8)
    image = ax.imshow(rate, cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    ax.set_xticks(np.arange(len(kinds)), kinds)
    ax.set_yticks(np.arange(len(labels)), [f"{s} / {c}" for s, c in labels])
    ax.set_xlabel("fault")
    ax.set_ylabel("scenario / controller")
    fig.colorbar(image, ax=ax, label="survival rate")
    fig.tight_layout()
    return _save(fig, path)


def tuning(path: Path, values: list[float | None], feasible: list[bool], pareto: list[tuple[float, float]],
           points: list[tuple[float, float]], labels: tuple[str, str]) -> Path:
    """Left: objective per trial (feasible blue, infeasible red); right: objective vs the second
    metric of the feasible trials with their Pareto front (the objective optimised, the second
    metric minimised)."""
    fig = Figure(figsize=(11, 4), dpi=DPI)
    ax = fig.add_subplot(1, 2, 1)
    for ok, colour in ((True, "tab:blue"), (False, "tab:red")):
        pts = [(i, v) for i, (v, f) in enumerate(zip(values, feasible)) if v is not None and f == ok]
        if pts:
            ax.plot(*zip(*pts), "o", color=colour, alpha=0.7, label="feasible" if ok else "fell / failed")
    ax.set_xlabel("trial")
    ax.set_ylabel(labels[0])
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(1, 2, 2)
    if points:
        ax.plot(*zip(*points), "o", color="tab:blue", alpha=0.5)
    if pareto:
        ax.plot(*zip(*sorted(pareto)), "-o", color="tab:orange", label="Pareto front")
        ax.legend(fontsize=8)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig).print_png(str(path))
    return path
