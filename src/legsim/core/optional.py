"""Optional dependencies (pyproject.toml's extras): import one, or say in one line which extra
brings it."""

import importlib
from types import ModuleType

from legsim.core.errors import LegsimInputError


def require(module: str, package: str, extra: str, needed_by: str) -> ModuleType:
    """The imported ``module``; a LegsimInputError "<needed_by> needs <package>: pip install
    'legsim[<extra>]'" when it is not installed."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise LegsimInputError(f"{needed_by} needs {package}: pip install 'legsim[{extra}]'") from None
