"""Drive a campaign: run the tasks not yet stored, store each row as it arrives, show progress,
then compact the store and write the report.

The spec (campaign_store) holds ``base`` (the scenario table every run starts from), ``tasks``,
``time_limit_s`` and the campaign's kind; a resumed campaign reads the same spec and skips the
tasks whose config hash is already stored, so nothing is run or stored twice.
"""

from contextlib import contextmanager
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from legsim.app.campaign import store
from legsim.app.campaign.backend import Backend, runner

STATUS_KINDS = {"ok": "ok", "fell": "fell", "diverged": "failed", "error": "failed"}


def pending_tasks(folder: Path, spec: dict) -> list[dict]:
    """The spec's tasks whose results are not stored yet."""
    done = store.stored_hashes(folder)
    return [t for t in spec["tasks"] if t["config_hash"] not in done]


def execute(folder: Path, spec: dict, backend: Backend, quiet: bool = False) -> list[dict]:
    """Run the pending tasks of the campaign in ``folder``; returns all rows (compacted)."""
    store.remove_stale_temporaries(folder)
    tasks = pending_tasks(folder, spec)
    total, already = len(spec["tasks"]), len(spec["tasks"]) - len(tasks)
    typer.echo(f"{already} of {total} runs already stored, {len(tasks)} to run", err=True)
    with progress_bar(total, already, quiet) as progress:
        def on_row(row: dict) -> None:
            store.write_row(folder, row)
            progress.count(row)

        with runner(backend, spec["base"], spec["time_limit_s"], tasks[0] if tasks else None) as batch:
            batch.run(tasks, on_row, progress.start)
    return store.compact(folder)


class _Counts:
    """The bar's task and the completed / failed / fell counts shown beside it."""

    def __init__(self, bar: Progress | None, total: int, already: int):
        self.bar, self.total, self.already = bar, total, already
        self.counts = {"ok": 0, "fell": 0, "failed": 0}
        self.task = None

    def start(self) -> None:
        if self.bar is not None and self.task is None:
            self.bar.start()
            self.task = self.bar.add_task("runs", total=self.total, completed=self.already, **self.counts)

    def count(self, row: dict) -> None:
        self.counts[STATUS_KINDS[row["status"]]] += 1
        if self.task is not None:
            self.bar.update(self.task, advance=1, **self.counts)


@contextmanager
def progress_bar(total: int, already: int, quiet: bool):
    """A rich bar on stderr (ETA, ok / fell / failed counts), started only once the workers exist."""
    if quiet:
        yield _Counts(None, total, already)
        return
    columns = (TextColumn("campaign"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
               TextColumn("ETA"), TimeRemainingColumn(),
               TextColumn("ok {task.fields[ok]}  fell {task.fields[fell]}  failed {task.fields[failed]}"))
    bar = Progress(*columns, console=Console(stderr=True), auto_refresh=True)
    counts = _Counts(bar, total, already)
    try:
        yield counts
    finally:
        bar.stop()
