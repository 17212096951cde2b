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
0.68, measured: ~4.3 µs a call for 30 arrays in a NamedTuple, 1.9 µs as 30 positional arrays; about
0.7 µs for each named tuple however small: the PID step, with its law and memory as two, went from
1.2 to 3 µs, and the default trot lost 10 % of its speed before its per-step calls were bound).
For the calls made every physics step with bundles built once, ``bind`` resolves the compiled
version once, with the bundles' types, and returns it with the bundles applied: the call then only
unboxes the tuples (1.2 µs for the same 30 arrays, faster than the positional call). This is safe
because a bound bundle cannot change type: a tuple's items are fixed, and an array keeps its
dtype, dimensions and layout for life.

A kernel that also takes the step's inputs (a controller's references and measurements) is a
:func:`kernel_call`: its bundles are bound, and so are the input arrays of the latest call; a call
with the very same array objects (the loop's buffers, filled in place) takes the bound version, a
call with other arrays binds again (a few times: a caller that passes new arrays every call is
then dispatched as usual, which gives the same results). Inputs are arrays only (a scalar is a
new object every call: pass it in a buffer of a bundle).
"""

from functools import partial
from typing import Callable

from numba import typeof

MAX_BINDS = 4  # a kernel_call binds this many input sets, then leaves new ones to the dispatcher


def bind(kernel, *bundles) -> Callable[[], object]:
    """``kernel(*bundles)`` as a call of no arguments, its compiled version chosen now for the
    bundles' types. The bundles are built once and never replaced (a kernel that needs a new value
    each call reads it from a buffer in a bundle: the plant copies a torque command into its own
    array first). Without numba (NUMBA_DISABLE_JIT) it is plain partial application."""
    if not hasattr(kernel, "compile"):
        return partial(kernel, *bundles)
    compiled = kernel.compile(tuple(typeof(bundle) for bundle in bundles))
    return partial(compiled, *bundles)


def kernel_call(kernel, *bundles, inputs: int) -> Callable:
    """``kernel(*bundles, *x)`` as a call of the ``inputs`` arrays x: ``kernel_call(k, law, memory,
    inputs=2)(q_ref, q)`` runs ``k(law, memory, q_ref, q)``, compiled (``bind``) for the bundles and
    the latest call's arrays; a call with those very objects takes the bound version, one with
    other arrays binds again (MAX_BINDS times, then it is dispatched as usual: same results).

    The call checks identity only (``a is a_bound`` per input), in a function made for its number
    of inputs (a generic ``*args`` version, with its tuple and ``map``, cost twice as much: 0.9
    against 0.5 µs for five inputs, the dispatcher 0.7)."""
    return _maker(inputs)(kernel, bundles, bind, MAX_BINDS)


_TEMPLATE = """
def make(kernel, bundles, bind, binds):
    {unset}
    bound = None
    def call({args}):
        nonlocal {cells}, bound, binds
        if {same}:
            return bound()
        if binds > 0:
            binds -= 1
            {cells} = {args}
            bound = bind(kernel, *bundles, {args})
            return bound()
        return kernel(*bundles, {args})
    return call
"""
_MAKERS: dict[int, Callable] = {}


def _maker(n: int) -> Callable:
    """The factory of n-input calls (generated once per n)."""
    if n not in _MAKERS:
        if n < 1:
            raise ValueError(f"kernel_call needs at least one input (use bind for none), got {n}")
        names = range(n)
        source = _TEMPLATE.format(
            unset="; ".join(f"i{i} = _UNSET" for i in names), args=", ".join(f"a{i}" for i in names),
            cells=", ".join(f"i{i}" for i in names), same=" and ".join(f"a{i} is i{i}" for i in names),
        )
        namespace = {"_UNSET": object()}
        exec(source, namespace)  # noqa: S102 - fixed template, only the number of inputs varies
        _MAKERS[n] = namespace["make"]
    return _MAKERS[n]
