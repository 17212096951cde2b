"""Dense linear algebra for the small systems solved every physics step (n ≲ 30).

Hand-written scalar loops compiled by numba: at these sizes they beat a LAPACK call's fixed
overhead several times and allocate nothing but the result.
"""

from numba import njit


@njit(cache=True)
def lu_solve(A, b):
    """Solve A x = b (A (n, n) general, b (n,)) by Gaussian elimination with partial pivoting;
    A and b are left unchanged. Returns x (n,)."""
    n = A.shape[0]
    M = A.copy()
    x = b.copy()
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(M[row, col]) > abs(M[pivot, col]):
                pivot = row
        if pivot != col:
            for k in range(n):
                M[col, k], M[pivot, k] = M[pivot, k], M[col, k]
            x[col], x[pivot] = x[pivot], x[col]
        for row in range(col + 1, n):
            factor = M[row, col] / M[col, col]
            if factor != 0.0:
                for k in range(col, n):
                    M[row, k] -= factor * M[col, k]
                x[row] -= factor * x[col]
    for row in range(n - 1, -1, -1):
        s = x[row]
        for k in range(row + 1, n):
            s -= M[row, k] * x[k]
        x[row] = s / M[row, row]
    return x
