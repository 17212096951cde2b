"""Running the ``legsim`` command line from tests: as a user would (a child process) or in-process."""

import subprocess
import sys
from pathlib import Path

import pytest

from legsim.app.cli import main as cli


def legsim_process(*args: str, cwd: Path, timeout_s: float = 300.0) -> subprocess.CompletedProcess:
    """Run ``python -m legsim ARGS`` in ``cwd`` and capture its output."""
    return subprocess.run([sys.executable, "-m", "legsim", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout_s)  # fmt: skip


def legsim_inline(argv: list[str], capsys) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``legsim ARGV`` run in this process (capsys: pytest's fixture)."""
    with pytest.raises(SystemExit) as exit_info:
        cli.main(argv)
    captured = capsys.readouterr()
    return exit_info.value.code, captured.out, captured.err
