"""How the numba kernels take their arguments: named tuples, and ``bind`` for the per-step calls.

A kernel with a long positional argument list fails silently when one argument slips out of
order. legsim's kernels take ``typing.NamedTuple`` bundles instead (fields named with their shapes
and units, built in one place next to the kernel), plus named integer constants for modes. Of the
structures numba offers, named tuples are the ones that keep ``cache=True`` and cost nothing inside
compiled code:

- ``jitclass``: a kernel that takes one cannot be cached, so every process would recompile them;
- ``structref``: caches, but needs a type class, a proxy class and a constructor that numba
  compiles again in every process (not cached), per structure;
- ``NamedTuple``: typed by field; attribute access compiles to the same code as a positional
  argument, so results are bit-for-bit those of the positional kernels.

Their one price is at the call from Python: numba's dispatcher computes a type fingerprint of
every argument on every call, and a named tuple's fingerprint spells out its field names (numba
0.68, measured: ~4.3 µs a call for 30 arrays in a NamedTuple, 1.9 µs as 30 positional arrays).
For the calls made every physics step with bundles built once, ``bind`` resolves the compiled
version once, with the bundles' types, and returns it with the bundles applied: the call then only
unboxes the tuples (1.2 µs for the same 30 arrays, faster than the positional call). This is safe
because a bound bundle cannot change type: a tuple's items are fixed, and an array keeps its
dtype, dimensions and layout for life.

A kernel that also takes the step's inputs (a controller's references and measurements) is a
:class:`KernelCall`: its bundles are bound, and so are the input arrays of the latest call; a call
with the very same array objects (the loop's buffers, filled in place) takes the bound version, a
call with other arrays binds again (a few times: a caller that passes new arrays every call is
then dispatched as usual, which gives the same results). Inputs are arrays only (a scalar is a
new object every call: pass it in a buffer of a bundle).
"""

from functools import partial
from operator import is_
from typing import Callable

from numba import typeof

MAX_BINDS = 4  # a KernelCall binds this many input sets, then leaves new ones to the dispatcher
_UNBOUND = (object(),)  # inputs no call can match


def bind(kernel, *bundles) -> Callable[[], object]:
    """``kernel(*bundles)`` as a call of no arguments, its compiled version chosen now for the
    bundles' types. The bundles are built once and never replaced (a kernel that needs a new value
    each call reads it from a buffer in a bundle: the plant copies a torque command into its own
    array first). Without numba (NUMBA_DISABLE_JIT) it is plain partial application."""
    if not hasattr(kernel, "compile"):
        return partial(kernel, *bundles)
    compiled = kernel.compile(tuple(typeof(bundle) for bundle in bundles))
    return partial(compiled, *bundles)


class KernelCall:
    """``kernel(*bundles, *inputs)`` for a caller that passes the same input arrays call after
    call: ``KernelCall(k, law, memory)(q_ref, q)`` runs ``k(law, memory, q_ref, q)``, compiled once
    (``bind``) for the bundles and the first call's inputs; later calls whose inputs are those
    very objects skip numba's dispatch, others are dispatched as usual (same results)."""

    __slots__ = ("_kernel", "_bundles", "_inputs", "_bound", "_binds_left")

    def __init__(self, kernel, *bundles):
        self._kernel, self._bundles, self._inputs, self._bound = kernel, bundles, _UNBOUND, None
        self._binds_left = MAX_BINDS

    def __call__(self, *inputs):
        if len(inputs) == len(self._inputs) and all(map(is_, inputs, self._inputs)):
            return self._bound()
        if self._binds_left > 0:
            self._binds_left -= 1
            self._inputs, self._bound = inputs, bind(self._kernel, *self._bundles, *inputs)
            return self._bound()
        return self._kernel(*self._bundles, *inputs)
