"""core.kernel_args.bind: a bound kernel is the kernel, compiled once for its bundles' types."""

from typing import NamedTuple

import numpy as np
from numba import njit, typeof

from legsim.core.kernel_args import MAX_BINDS, bind, kernel_call


class Spring(NamedTuple):
    """A bundle like the plant's: arrays it reads and writes, and a scalar."""

    position: np.ndarray
    force: np.ndarray
    stiffness: float


@njit(cache=True)
def _hooke(spring):
    """force = −k·x; returns Σ force."""
    total = 0.0
    for i in range(spring.position.shape[0]):
        spring.force[i] = -spring.stiffness * spring.position[i]
        total += spring.force[i]
    return total


def test_bound_kernel_reads_and_writes_the_bundle_buffers():
    """F = −k x on the bundle's own arrays, call after call: the bound call sees what the caller
    wrote into the buffers since binding (x changes in place) and writes where the caller reads."""
    spring = Spring(np.array([0.1, -0.2, 0.3]), np.zeros(3), 200.0)
    step = bind(_hooke, spring)
    assert step() == _hooke(spring) == -200.0 * 0.2
    spring.position[:] = [1.0, 2.0, 3.0]
    assert step() == -200.0 * 6.0
    np.testing.assert_array_equal(spring.force, [-200.0, -400.0, -600.0])


def test_bind_compiles_the_version_of_the_bundle_types():
    """The compiled version bind chose is the one for typeof(bundle): the dispatcher's own."""
    spring = Spring(np.zeros(2), np.zeros(2), 1.0)
    bind(_hooke, spring)
    assert (typeof(spring),) in _hooke.signatures


def test_bind_without_numba_is_partial_application():
    """A plain function (NUMBA_DISABLE_JIT makes kernels plain functions) is applied as it is."""
    spring = Spring(np.array([2.0]), np.zeros(1), 3.0)
    assert bind(_hooke.py_func, spring)() == -6.0
    assert spring.force[0] == -6.0


@njit(cache=True)
def _scaled_sum(spring, x):
    """k·Σ x (x of any numeric dtype)."""
    total = 0.0
    for i in range(x.shape[0]):
        total += x[i]
    return spring.stiffness * total


def test_kernel_call_binds_inputs_by_identity_and_stays_correct_for_others():
    """Calls with the bound array (changed in place) use the bound version; arrays of another
    dtype or shape are bound anew, and after MAX_BINDS new input sets the dispatcher takes over:
    every call returns k·Σx whatever it is given."""
    spring = Spring(np.zeros(1), np.zeros(1), 2.0)
    call = kernel_call(_scaled_sum, spring, inputs=1)
    x = np.array([1.0, 2.0])
    assert call(x) == 6.0
    x[:] = [3.0, 4.0]
    assert call(x) == 14.0
    others = [np.array([1, 2, 3]), np.arange(5.0), np.array([0.5], dtype=np.float32)]
    others += [np.full(k, 1.0) for k in range(1, MAX_BINDS + 3)]
    for other in others:
        assert call(other) == 2.0 * float(np.sum(other))
