"""report.md of a campaign: what ran, how many runs ended ok / fell / failed, and per kind a
table (sweep: metrics per parameter point; faults: survival per fault; tune: the best trial)
with its plots under plots/."""

from pathlib import Path

import numpy as np

from legsim.app.plots import campaign as plots

FAILED = ("error", "diverged")
SWEEP_COLUMNS = (("distance_m", ".3f"), ("mean_speed_mps", ".3f"), ("cost_of_transport", ".2f"),
                 ("joint_rmse_rad", ".4f"))


def write_report(folder: Path, spec: dict, rows: list[dict], sections: list[str]) -> Path:
    """Write report.md: the header and counts, then ``sections`` (Markdown blocks)."""
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "fell", "diverged", "error")}
    lines = [
        f"# legsim {spec['kind']}: {spec['scenario']}",
        "",
        f"{len(rows)} of {len(spec['tasks'])} runs stored: " + ", ".join(f"{n} {s}" for s, n in counts.items()) + ".",
        f"Options: {spec['options']}",
        "",
        *sections,
    ]
    failed = [r for r in rows if r["status"] in FAILED]
    if failed:
        lines += ["## Failed runs", "", *(f"- run {r['run']}: {r['error']}" for r in failed[:50]), ""]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def sweep_section(folder: Path, rows: list[dict], keys: list[str]) -> list[str]:
    """Mean metrics over the seeds of each parameter point, and a metric-vs-parameter plot per key."""
    points: dict[tuple, list[dict]] = {}
    for r in rows:
        points.setdefault(tuple(r.get(k) for k in keys), []).append(r)
    header = [*keys, "runs", "fell", "failed", *(m for m, _ in SWEEP_COLUMNS)]
    lines = ["## Metrics per parameter point (mean over seeds of the runs that did not fail)", "",
             "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for point, group in points.items():
        good = [r for r in group if r["status"] not in FAILED]
        cells = [_cell(v) for v in point] + [str(len(group)), str(sum(r["status"] == "fell" for r in group)),
                                             str(len(group) - len(good))]
        cells += [_mean(good, metric, fmt) for metric, fmt in SWEEP_COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for key in keys:
        if any(isinstance(r.get(key), (int, float)) and not isinstance(r.get(key), bool) for r in rows):
            plot = plots.metric_vs_parameter(folder / "plots" / f"{_file_name(key)}.png", rows, key)
            lines += [f"![metrics vs {key}](plots/{plot.name})", ""]
    return lines


def _mean(rows: list[dict], metric: str, fmt: str) -> str:
    values = [r[metric] for r in rows if isinstance(r.get(metric), (int, float))]
    return format(float(np.mean(values)), fmt) if values else "—"


def _cell(value) -> str:
    return "—" if value is None else f"{value:g}" if isinstance(value, float) else str(value)


def _file_name(key: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in key)
