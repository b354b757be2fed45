"""Dot products and the LU solve of the step's modal system, in a fixed summation order.

Loops whose start is not a literal 0 run over unsigned indices (``_u``): numba then emits
no test for negative (wrap-around) indices, and LLVM vectorizes the element-wise loops.
The results are the same bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_u = np.uint64
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)
_U4 = np.uint64(4)


# Dot products sum X[..., j] y[j] for j in [start, stop) over a row of a 2-D, 3-D or 4-D
# array given by its leading indices, with four independent partial sums: a fixed summation
# order, reproducible bit for bit, that does not wait on one add chain. Indexing in place
# creates no views in the inner loops.
@njit(cache=True, inline="always")
def _dot2(X, i, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = _u(start)
    end = _u(stop)
    while j + _U3 < end:
        s0 += X[i, j] * y[j]
        s1 += X[i, j + _U1] * y[j + _U1]
        s2 += X[i, j + _U2] * y[j + _U2]
        s3 += X[i, j + _U3] * y[j + _U3]
        j += _U4
    while j < end:
        s0 += X[i, j] * y[j]
        j += _U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _dot3(X, i0, i1, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = _u(start)
    end = _u(stop)
    while j + _U3 < end:
        s0 += X[i0, i1, j] * y[j]
        s1 += X[i0, i1, j + _U1] * y[j + _U1]
        s2 += X[i0, i1, j + _U2] * y[j + _U2]
        s3 += X[i0, i1, j + _U3] * y[j + _U3]
        j += _U4
    while j < end:
        s0 += X[i0, i1, j] * y[j]
        j += _U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _dot4(X, i0, i1, i2, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = _u(start)
    end = _u(stop)
    while j + _U3 < end:
        s0 += X[i0, i1, i2, j] * y[j]
        s1 += X[i0, i1, i2, j + _U1] * y[j + _U1]
        s2 += X[i0, i1, i2, j + _U2] * y[j + _U2]
        s3 += X[i0, i1, i2, j + _U3] * y[j + _U3]
        j += _U4
    while j < end:
        s0 += X[i0, i1, i2, j] * y[j]
        j += _U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _lu_inplace_from(A, j0, n):
    """LU factorisation in place, without pivoting, of the block ``A[j0:n, j0:n]`` (the
    matrix is strongly diagonally dominant: a0 = 4/dt^2 on the diagonal against moving-mass
    terms of order m_w phi^2)."""
    for k in range(j0, n):
        piv = A[k, k]
        for i in range(k + 1, n):
            A[i, k] /= piv
        for i in range(k + 1, n):
            lik = A[i, k]
            if lik != 0.0:
                for j in range(_u(k + 1), _u(n)):
                    A[i, j] -= lik * A[k, j]


@njit(cache=True)
def _lu_solve(A, n, b):
    for i in range(n):
        b[i] -= _dot2(A, i, b, 0, i)
    for i in range(n - 1, -1, -1):
        b[i] = (b[i] - _dot2(A, i, b, i + 1, n)) / A[i, i]
