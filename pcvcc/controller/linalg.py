"""Small dense linear algebra written out in SX, so that the generated C is straight-line code.

CasADi's generic `solve` on SX builds a QR factorisation that does not know the matrix is
symmetric positive definite; an LDL' factorisation of the 6x6 KK' is cheaper and needs no sqrt.
"""

from __future__ import annotations

import contextlib
from typing import Iterator

import casadi as ca


@contextlib.contextmanager
def as_written() -> Iterator[None]:
    """SX built (or re-evaluated) in this block keeps the operations as written.

    CasADi simplifies on the fly, and one of its rules turns `v * (1 / d)` back into `v / d`:
    the reciprocal of a pivot would become one division per use again. Codegen re-evaluates a
    Function (functions.renamed) inside this block too, so the C has the graph built here.
    """
    before = ca.GlobalOptions.getSimplificationOnTheFly()
    ca.GlobalOptions.setSimplificationOnTheFly(False)
    try:
        yield
    finally:
        ca.GlobalOptions.setSimplificationOnTheFly(before)


def ldl_factor(A: ca.SX) -> tuple[list[list[ca.SX]], list[ca.SX], list[ca.SX]]:
    """LDL' factorisation of a symmetric positive definite matrix (lower triangle is read).

    Two savings over the textbook loop, both exact in meaning:
    * each pivot is divided into once: its reciprocal scales the column below it and, in
      `ldl_solve`, the diagonal solve (a division costs an FPU 14 (single) to about 30 (double)
      cycles against one for a multiplication, and a 6x6 factor and solve would otherwise divide
      21 times by 6 distinct numbers);
    * the column before scaling, U[i][j] = L[i][j] d[j], is kept, so every update term
      L[i][k] d[k] L[j][k] is one product L[i][k] U[j][k] instead of two.

    Returns:
        (L, d, d_inv): unit lower-triangular factor as nested lists (L[i][j], j < i), the
        diagonal d and its reciprocals 1 / d.
    """
    n = A.shape[0]
    L: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]
    U: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]
    d: list[ca.SX] = [ca.SX(0)] * n
    d_inv: list[ca.SX] = [ca.SX(0)] * n
    for j in range(n):
        dj = A[j, j]
        for k in range(j):
            dj = dj - L[j][k] * U[j][k]
        d[j] = dj
        d_inv[j] = 1 / dj
        for i in range(j + 1, n):
            v = A[i, j]
            for k in range(j):
                v = v - L[i][k] * U[j][k]
            U[i][j] = v
            with as_written():
                L[i][j] = v * d_inv[j]
    return L, d, d_inv


def ldl(A: ca.SX) -> tuple[list[list[ca.SX]], list[ca.SX]]:
    """`ldl_factor` without the reciprocals: (L, d)."""
    L, d, _ = ldl_factor(A)
    return L, d


def ldl_solve(factor: tuple, b: ca.SX) -> ca.SX:
    """Solve (L D L') x = b for every column of b, given `ldl_factor`'s (L, d, d_inv) (or
    `ldl`'s (L, d), whose reciprocals are then formed here)."""
    L, d = factor[0], factor[1]
    d_inv = factor[2] if len(factor) > 2 else [1 / di for di in d]
    n = len(d)
    cols = []
    for c in range(b.shape[1]):
        y = [b[i, c] for i in range(n)]
        for i in range(n):
            for k in range(i):
                y[i] = y[i] - L[i][k] * y[k]
        with as_written():
            z = [y[i] * d_inv[i] for i in range(n)]
        for i in reversed(range(n)):
            for k in range(i + 1, n):
                z[i] = z[i] - L[k][i] * z[k]
        cols.append(ca.vertcat(*z))
    return ca.horzcat(*cols)


def spd_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """x = A^-1 b for symmetric positive definite A."""
    return ldl_solve(ldl_factor(A), b)


def gram(K: ca.SX) -> ca.SX:
    """K K' computed once per pair: the product is symmetric, which SX multiplication does not
    know, so it would compute both triangles."""
    n = K.shape[0]
    A = ca.SX.zeros(n, n)
    for i in range(n):
        for j in range(i + 1):
            A[i, j] = ca.dot(K[i, :], K[j, :])
            A[j, i] = A[i, j]
    return A


def clamp(x: ca.SX, lo: ca.SX, hi: ca.SX) -> ca.SX:
    """Projection onto the box [lo, hi] (the activation P of Eq. 27)."""
    return ca.fmin(ca.fmax(x, lo), hi)
