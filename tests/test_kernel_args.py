"""core.kernel_args.bind: a bound kernel is the kernel, compiled once for its bundles' types."""

from typing import NamedTuple

import numpy as np
from numba import njit, typeof

from legsim.core.kernel_args import bind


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
