"""Small dense linear algebra for compiled kernels: the 3 × 3 inverse by the adjugate (no LAPACK
call, no allocation), shared by the task-space sliding mode and the attitude EKF, and the 3 × 3
product (numba's ``@`` calls BLAS, ~1 µs a product at this size), used by the biped's leg IK."""

import numpy as np
from numba import njit


@njit(cache=True)
def matmul3(a, b):
    """(3, 3) a·b of two 3 × 3 matrices, as scalar loops."""
    out = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            out[r, c] = a[r, 0] * b[0, c] + a[r, 1] * b[1, c] + a[r, 2] * b[2, c]
    return out


@njit(cache=True)
def inverse3(m, out):
    """out (3, 3) = m⁻¹ for a 3 × 3 matrix m (adjugate / determinant); m must be invertible."""
    out[0, 0] = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
    out[0, 1] = m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]
    out[0, 2] = m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]
    out[1, 0] = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
    out[1, 1] = m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]
    out[1, 2] = m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]
    out[2, 0] = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
    out[2, 1] = m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]
    out[2, 2] = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    inv_det = 1.0 / (m[0, 0] * out[0, 0] + m[0, 1] * out[1, 0] + m[0, 2] * out[2, 0])
    for r in range(3):
        for c in range(3):
            out[r, c] *= inv_det
