"""Numba's compile time, measured apart from the simulation's: the kernels (``@njit(cache=True)``)
compile at their first call when the on-disk cache has no entry for them (a fresh install, an
edited kernel), and are loaded from it afterwards. Numba's event API reports each compilation
("numba:compile", not a cache load); a CompileWatch adds up the outermost ones and can announce
the first."""

import sys
import time
from contextlib import contextmanager
from typing import Callable, Iterator

from numba.core import event

COMPILE_NOTICE = "legsim: compiling the numba kernels (first run only; about a minute)…"


class CompileWatch(event.Listener):
    """``seconds``: wall time [s] spent compiling while installed (nested compilations counted
    once); ``on_first()`` is called once, just before the first compilation starts."""

    def __init__(self, on_first: Callable[[], None] | None = None):
        self.seconds = 0.0
        self.on_first = on_first
        self.compiled = False
        self._depth = 0
        self._started = 0.0

    def on_start(self, _event) -> None:
        if self._depth == 0:
            if not self.compiled and self.on_first is not None:
                self.on_first()
            self.compiled = True
            self._started = time.perf_counter()
        self._depth += 1

    def on_end(self, _event) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.seconds += time.perf_counter() - self._started


def announce_compiling() -> None:
    """Say why a fresh install's first run sits still. Printed to sys.stderr, which a live rich
    progress bar redirects above itself (click's echo would write onto the bar's line)."""
    print(COMPILE_NOTICE, file=sys.stderr, flush=True)


@contextmanager
def watch_compiles(on_first: Callable[[], None] | None = None) -> Iterator[CompileWatch]:
    """A CompileWatch installed for the ``with`` block."""
    watch = CompileWatch(on_first)
    with event.install_listener("numba:compile", watch):
        yield watch
