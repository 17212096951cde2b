"""Writing a folder's files one step at a time, so that a writer that raises loses only its own
file: the failure (which step, its error line, its traceback) is kept, the next steps still run,
and the folder records it (status ``error``, error.txt) instead of vanishing with a traceback."""

import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, TypeVar

from legsim.core.errors import error_line

T = TypeVar("T")
ERROR_FILE = "error.txt"


@dataclass(frozen=True)
class StepFailure:
    """step: what the writer writes, e.g. ``plots/*.png``; error: ``<Type>: <message>`` on one
    line; traceback: the Python traceback."""

    step: str
    error: str
    traceback: str


class WriteSteps:
    """Runs writers one by one; ``failures`` holds those that raised, in order."""

    def __init__(self, prefix: str = ""):
        self.prefix = prefix  # names the sub-folder in the step of a nested folder's failure
        self.failures: list[StepFailure] = []

    def run(self, step: str, write: Callable[..., T], *args) -> T | None:
        """``write(*args)``; if it raises an Exception, record it under ``step`` and return None."""
        try:
            return write(*args)
        except Exception as err:  # noqa: BLE001 - one writer's bug must not lose the folder's other files
            self.failures.append(StepFailure(self.prefix + step, error_line(err), traceback.format_exc()))
            return None


def failure_text(failures: list[StepFailure], earlier: str | None = None) -> str:
    """The content of error.txt: ``earlier`` (the simulation's traceback) and each failure's."""
    parts = [earlier.rstrip("\n")] if earlier else []
    parts += [f"writing {f.step} failed:\n{f.traceback.rstrip()}" for f in failures]
    return "\n\n".join(parts) + "\n"


def failure_line(failures: list[StepFailure], error_file: Path) -> str:
    """One line for the terminal naming the failed steps and pointing at ``error_file``."""
    steps = ", ".join(f.step for f in failures)
    return f"writing {steps} failed ({failures[0].error}); the data are kept, traceback in {error_file}"
