"""Stress matrices (seed 002 §5.3): joint controllers × scenarios × fault kinds × N seeds, one
random fault per run, and the survival of every cell with its Wilson 95 % interval.

A cell is (controller, scenario, fault kind). Each run is a fault-campaign run
(app/campaign/faults.py) of its scenario with ``control.joint`` set to the cell's controller.
The fault of (kind, seed i) is drawn from the scenario's base seed and duration, so every
controller of a scenario meets the same faults. Each task carries its scenario's name and table
(its own ``base``, campaign_spec.resolve); report.md, cells.csv and plots/survival_matrix.png
hold the cells, worst first, and results.parquet gains a ``scenario`` column.
"""

import csv
from pathlib import Path

from rich.console import Console
from rich.table import Table

from legsim.app.plots import campaign as plots
from legsim.app.campaign import store
from legsim.app.campaign.faults import CONFIDENCE, fault_lists, survival_lines, survival_table, worst_line
from legsim.app.campaign.spec import check_run_count, make_tasks
from legsim.core.config.base import seed_range
from legsim.core.layout import layout_of
from legsim.core.errors import LegsimInputError

CELL_KEYS = ("control.joint", "scenario", "fault.kind")
CELL_HEADERS = ("controller", "scenario", "fault")
CSV_COLUMNS = ("runs", "survived", "failed", "survival", "ci_low", "ci_high")


def parse_names(option: str, text: str) -> list[str]:
    """``a,b,...`` -> distinct non-empty names; an empty or repeated list is a LegsimInputError."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise LegsimInputError(f"{option} {text!r}: expected a comma-separated list, e.g. default,rough,slope")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise LegsimInputError(f"{option}: {', '.join(repeated)} listed twice")
    return names


def matrix_tasks(bases: list, controllers: list[str], kinds: list[str], n_seeds: int) -> list[dict]:
    """Every run of the matrix, scenario-major, then controller, fault kind and seed; ``bases``:
    one cli_campaign.CampaignBase per scenario. Each task holds ``scenario`` and its ``base``."""
    check_run_count(len(bases) * len(controllers) * len(kinds) * n_seeds, "runs")
    tasks = []
    for base in bases:
        seeds = list(seed_range(base.seed, n_seeds))
        faults = fault_lists(kinds, seeds, base.duration_s, base.seed, layout_of(base.cfg.robot.source))
        overrides = [{"control.joint": c} for c in controllers for _ in kinds]
        for task in make_tasks(base.table, overrides, seeds, faults * len(controllers)):
            tasks.append(task | {"index": len(tasks), "scenario": base.name, "base": base.table})
    if len({t["config_hash"] for t in tasks}) < len(tasks):
        raise LegsimInputError("--scenarios: two scenarios give the same runs; list each once")
    return tasks


def matrix_section(folder: Path, spec: dict, rows: list[dict]) -> tuple[list[str], list[dict]]:
    """(report lines, cells): the survival of every cell, worst first, as a table, cells.csv and
    the heatmap; rewrites results.parquet with each run's scenario."""
    scenario_of = {t["index"]: t["scenario"] for t in spec["tasks"]}
    rows = [r | {"scenario": scenario_of[r["run"]]} for r in rows]
    store.compact(folder, rows)
    table = survival_table(rows, CELL_KEYS)
    write_cells(folder / "cells.csv", table)
    lines = [f"## Survival per controller × scenario × fault ({CONFIDENCE:.0%} Wilson intervals)", "",
             *survival_lines(table, CELL_KEYS, CELL_HEADERS, "cell"), "Cells as CSV: [cells.csv](cells.csv).", ""]
    options = spec["options"]
    if any("survival" in t for t in table):
        plots.survival_matrix(folder / "plots" / "survival_matrix.png", table,
                              options["controllers"], options["scenarios"], options["faults"])
        lines += ["![survival per cell](plots/survival_matrix.png)", ""]
    return lines, table


def write_cells(path: Path, table: list[dict]) -> None:
    """cells.csv: controller, scenario, fault, runs, survived, failed, survival, ci_low, ci_high."""
    with open(path, "w", newline="", encoding="utf-8") as sink:
        writer = csv.writer(sink)
        writer.writerow([*CELL_HEADERS, *CSV_COLUMNS])
        for t in table:
            writer.writerow([*(t[k] for k in CELL_KEYS), *(t.get(c, "") for c in CSV_COLUMNS)])


def print_cells(table: list[dict]) -> None:
    """The cells on stdout as a table, worst first, and the worst cell named."""
    grid = Table(title=f"survival per cell ({CONFIDENCE:.0%} Wilson intervals), worst first", title_justify="left")
    for i, column in enumerate([*CELL_HEADERS, "runs", "survived", "survival", "95 % interval", "failed"]):
        grid.add_column(column, justify="left" if i < len(CELL_HEADERS) else "right")
    for t in table:
        rated = "survival" in t
        grid.add_row(*(str(t[k]) for k in CELL_KEYS), str(t["runs"]), str(t["survived"]),
                     f"{t['survival']:.1%}" if rated else "—",
                     f"{t['ci_low']:.1%} – {t['ci_high']:.1%}" if rated else "—", str(t["failed"]))
    console = Console(width=max(Console().width, 110))
    console.print(grid)
    worst = worst_line(table, CELL_KEYS, "cell", mark="")
    if worst is not None:
        console.print(worst)
