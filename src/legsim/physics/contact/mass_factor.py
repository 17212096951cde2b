"""LDLᵀ of the implicit-damping metric M + h·D on MuJoCo's sparse layout of M(q), in numba.

MuJoCo's Euler step with joint damping D (dof_damping, which carries our joint friction) advances
(M + h·D) q̇⁺ = M q̇ + h·f, so whoever predicts the step's motion from the generalized forces (the
contact layer's W = J (M + h·D)⁻¹ Jᵀ) must use that metric, not M. MuJoCo keeps M in compressed
rows (data.M, nC entries, with model.M_rowadr, M_rownnz, M_colind): row i holds, in ascending
order, the columns of dof i's ancestors in the kinematic tree that can be nonzero (MuJoCo drops
the structural zeros, e.g. between the decoupled dofs of a free body at its centre of mass) and the
diagonal last. A tree matrix factors as M = Lᵀ·diag(d)·L (L unit lower triangular, Featherstone's
LTDL) without fill-in, as MuJoCo's own mj_factorI does on the same layout:

    for k = nv−1 … 0, for each ancestor i of k, nearest first:
        a = H[k, i] / H[k, k];  H[i, j] −= a·H[k, j] for j ancestor-or-self of i;  L[k, i] = a

Row i's columns are the first ``M_rownnz[i]`` columns of any descendant's row, so each update is
one contiguous slice. With y = L⁻ᵀ x (``solve_lt``), xᵀ(M + h·D)⁻¹z = Σ_q y_q (L⁻ᵀz)_q / d_q,
which is all a Delassus operator needs: no back substitution. Doing this in one kernel with the
contact solve replaces four MuJoCo calls (factor, solve, and saving and restoring its own factor
of M, which mj_step2 still needs) by ~1 µs of work on the biped.
"""

from typing import NamedTuple

import numpy as np
from numba import njit


class MassMetric(NamedTuple):
    """M + h·D on MuJoCo's sparse layout and the scratch of its factor: mass (nC,) MuJoCo's data.M;
    rowadr, rownnz, colind (nv,) / (nC,) model.M_rowadr, M_rownnz, M_colind (int64); damping (nv,)
    model.dof_damping [N·m·s/rad]; ld (nC,) and diag_inv (nv,), written by ``factor_damped``."""

    mass: np.ndarray
    rowadr: np.ndarray
    rownnz: np.ndarray
    colind: np.ndarray
    damping: np.ndarray
    ld: np.ndarray
    diag_inv: np.ndarray


@njit(cache=True)
def factor_damped(metric, dt):
    """metric.ld ← L of M + dt·D in M's layout, metric.diag_inv (nv,) ← 1/d (MassMetric); dt [s]."""
    mass, rowadr, rownnz, colind, damping, ld, diag_inv = metric
    nv = rowadr.shape[0]
    ld[:] = mass
    for i in range(nv):
        ld[rowadr[i] + rownnz[i] - 1] += dt * damping[i]
    for k in range(nv - 1, -1, -1):
        start, last = rowadr[k], rowadr[k] + rownnz[k] - 1
        pivot = ld[last]
        for p in range(last - 1, start - 1, -1):  # ancestors i of k, nearest first
            i = colind[p]
            a = ld[p] / pivot
            row_i = rowadr[i]
            for q in range(rownnz[i]):  # H[i, j] −= a·H[k, j], j on i's chain (row k's first entries)
                ld[row_i + q] -= a * ld[start + q]
            ld[p] = a
        diag_inv[k] = 1.0 / pivot


@njit(cache=True)
def solve_lt(ld, rowadr, rownnz, colind, x):
    """x ← L⁻ᵀ x in place, x (nv,), L from ``factor_damped``."""
    for k in range(rowadr.shape[0] - 1, 0, -1):
        xk = x[k]
        if xk != 0.0:
            start = rowadr[k]
            for p in range(start, start + rownnz[k] - 1):
                x[colind[p]] -= ld[p] * xk

