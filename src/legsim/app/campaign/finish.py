"""The end of a campaign: its report, by kind (sweep, faults, matrix, tune), and the lines printed."""

from pathlib import Path

import typer

from legsim.app.campaign.report import sweep_section, write_report


def finish(folder: Path, spec: dict, rows: list[dict]) -> None:
    """Write report.md (and plots) for the campaign's kind; print the counts (a matrix: its cells)."""
    kind = spec["kind"]
    if kind == "faults":
        from legsim.app.campaign.faults import faults_section

        sections = faults_section(folder, rows)
    elif kind == "matrix":
        from legsim.app.campaign.matrix import matrix_section, print_cells

        sections, cells = matrix_section(folder, spec, rows)
        print_cells(cells)
    elif kind == "tune":
        sections = spec.get("report", [])
    else:
        sections = sweep_section(folder, rows, spec.get("keys", []))
    write_report(folder, spec, rows, sections)
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "fell", "diverged", "error")}
    typer.echo(f"{len(rows)} runs stored: " + ", ".join(f"{n} {s}" for s, n in counts.items()), err=True)
