"""What the commands that run simulations print: tables, the one stderr line of a run that
stopped early or lost a file, and the exit code of a run's status."""

import typer
from rich.console import Console

from legsim.app.output.summary_table import summary_table
from legsim.core.errors import error_line

EXIT_CODES = {"ok": 0, "fell": 0, "diverged": 1, "error": 1}


def rich_table(title: str, header: list[str], rows: list[list[str]]):
    """A rich Table: the first two columns left-aligned, the numbers right-aligned."""
    from rich.table import Table

    table = Table(title=title, title_justify="left")
    for i, column in enumerate(header):
        table.add_column(column, justify="left" if i < 2 else "right")
    for row in rows:
        table.add_row(*row)
    return table


def stop_line(message: str | None, saved, traceback_text: str | None) -> str | None:
    """The one stderr line of a run that stopped early (``message``) or whose folder lost a
    file to a writer that raised (``saved``: rundir.SavedRun); None when neither happened. A
    crash points at its traceback in error.txt."""
    from legsim.app.output.write_steps import ERROR_FILE, failure_line

    error_file = saved.folder / ERROR_FILE
    parts = []
    if message and traceback_text is None:
        parts.append(message)
    elif message:
        parts.append(f"run failed: {message}" + ("" if saved.failures else f" (traceback in {error_file})"))
    if saved.failures:
        parts.append(failure_line(saved.failures, error_file))
    return "; ".join(parts) or None


def print_summary(console: Console, summary: dict, title: str, saved) -> None:
    """Print the run's summary table (print_table)."""
    print_table(console, lambda: summary_table(summary, title=title), saved)


def print_table(console: Console, build, saved) -> None:
    """Print the table ``build()`` makes. One that cannot be made (its values are in the folder
    either way) gets one line instead of a traceback, or none when ``saved`` (rundir.SavedRun)
    lost a file: its line points at error.txt already."""
    try:
        table = build()
    except Exception as err:  # noqa: BLE001 - the folder is written; printing must not lose its path
        if not saved.failures:
            typer.echo(f"legsim: the summary table cannot be shown ({error_line(err)}); see {saved.folder}", err=True)
        return
    console.print(table)
