"""The campaign folder ``<out>/<kind>-<scenario>-<UTC time>/`` and its crash-safe result store.

    spec.json         the campaign: kind, scenario table, options, every task (written first)
    parts/<hash>.parquet   one row per completed run, named by its config hash
    results.parquet   all rows, one per run, sorted by run index (rebuilt from parts/)
    errors.txt        one line per failed run: run index, config hash, error line
    report.md, plots/ the summary report

The folder appears complete with its spec (rundir.publish: a temporary folder renamed into place).
Each result is written to a temporary file, fsynced and renamed to its final name, so a crash
(even SIGKILL) loses at most the runs in flight and never leaves a partial part; a part named
by the config hash cannot be stored twice. results.parquet is replaced the same way.
"""

import json
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from legsim.app.output.rundir import folder_name, publish
from legsim.core.errors import LegsimInputError, error_line

SPEC, PARTS, RESULTS, ERRORS = "spec.json", "parts", "results.parquet", "errors.txt"
FAILED = ("error", "diverged")


def create(out_dir: Path, name: str, spec: dict) -> Path:
    """A new campaign folder in ``out_dir`` holding ``spec`` and an empty parts/; its path."""

    def fill(tmp: Path) -> None:
        (tmp / SPEC).write_text(json.dumps(spec, indent=1) + "\n", encoding="utf-8")
        (tmp / PARTS).mkdir()

    return publish(out_dir, folder_name(name), fill)


def read_spec(folder: Path) -> dict:
    """The spec of an existing campaign folder (``--resume DIR``); LegsimInputError if it is none."""
    try:
        return json.loads((folder / SPEC).read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as err:  # RecursionError: JSON nested too deep
        reason = "no spec.json" if isinstance(err, FileNotFoundError) else f"unreadable spec.json ({err})"
        raise LegsimInputError(f"--resume {str(folder)!r}: not a campaign folder: {reason}") from None


def write_row(folder: Path, row: dict) -> None:
    """Store one run's row atomically as parts/<config_hash>.parquet."""
    _write_atomic(folder / PARTS / f"{row['config_hash']}.parquet", pa.Table.from_pylist([row]))


def stored_hashes(folder: Path) -> set[str]:
    """Config hashes of the runs already stored (temporary files of a crashed write are not)."""
    return {p.stem for p in (folder / PARTS).glob("*.parquet")}


def remove_stale_temporaries(folder: Path) -> None:
    """Delete the temporary files of writes a crash interrupted (never a stored part)."""
    for tmp in (folder / PARTS).glob(".*.tmp"):
        tmp.unlink(missing_ok=True)


def rows(folder: Path) -> list[dict]:
    """Every stored row, sorted by run index; a part that is not one row of a run (damaged on
    disk) is a LegsimInputError naming it."""
    return sorted((_read_part(p) for p in (folder / PARTS).glob("*.parquet")), key=lambda r: r["run"])


def _read_part(path: Path) -> dict:
    try:
        found = pq.read_table(path).to_pylist()
    except (OSError, ValueError, pa.ArrowException) as err:  # ArrowInvalid is a ValueError
        raise _damaged(path, error_line(err)) from None
    if len(found) != 1 or not isinstance(found[0].get("run"), int):
        raise _damaged(path, f"{len(found)} rows, expected one result row")
    return found[0]


def _damaged(path: Path, reason: str) -> LegsimInputError:
    return LegsimInputError(f"{path}: a damaged result ({reason}); delete it and resume the campaign (--resume) "
                            "to run it again")  # fmt: skip


def compact(folder: Path, found: list[dict] | None = None) -> list[dict]:
    """Rebuild results.parquet and errors.txt from parts/ (or from ``found``: tuning, where a
    repeated trial reuses a stored run); returns the rows."""
    stored = rows(folder) if found is None else found
    _write_atomic(folder / RESULTS, table(stored))
    lines = [f"run {r['run']} ({r['config_hash']}) {r['status']}: {r['error']}" for r in stored if r["status"] in FAILED]
    _write_text_atomic(folder / ERRORS, "".join(line + "\n" for line in lines))
    return stored


def table(found: list[dict]) -> pa.Table:
    """Rows as one table: every key of any row a column (None where a row lacks it)."""
    keys = list(dict.fromkeys(k for r in found for k in r))
    return pa.table({k: pa.array([r.get(k) for r in found]) for k in keys})


def _write_atomic(path: Path, table: pa.Table) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as sink:
        pq.write_table(table, sink, compression="zstd")
        sink.flush()
        os.fsync(sink.fileno())
    os.replace(tmp, path)


def _write_text_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
