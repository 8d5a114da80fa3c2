"""Small dense linear algebra written out in SX, so that the generated C is straight-line code.

CasADi's generic `solve` on SX builds a QR factorisation that does not know the matrix is
symmetric positive definite; an LDL' factorisation of the 6x6 KK' is cheaper and needs no sqrt.
"""

from __future__ import annotations

import casadi as ca


def ldl(A: ca.SX) -> tuple[list[list[ca.SX]], list[ca.SX]]:
    """LDL' factorisation of a symmetric positive definite matrix (lower triangle is read).

    The column before scaling, U[i][j] = L[i][j] d[j], is kept, so every update term
    L[i][k] d[k] L[j][k] is one product L[i][k] U[j][k] instead of two (exact in meaning).

    A reciprocal per pivot (v * (1 / d) instead of v / d, 61 divisions instead of 104 in the
    tracking step) was measured and left out: CasADi's on-the-fly simplification then no longer
    shares work between the step's factors, 46 more operations per solve, and on the emulated
    Cortex-M7 and M4F the step took 225 and 239 more instructions (5850 against 5625, 6117
    against 5878).

    Returns:
        (L, d): unit lower-triangular factor as nested lists (L[i][j], j < i) and the diagonal d.
    """
    n = A.shape[0]
    L: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]
    U: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]
    d: list[ca.SX] = [ca.SX(0)] * n
    for j in range(n):
        dj = A[j, j]
        for k in range(j):
            dj = dj - L[j][k] * U[j][k]
        d[j] = dj
        for i in range(j + 1, n):
            v = A[i, j]
            for k in range(j):
                v = v - L[i][k] * U[j][k]
            U[i][j] = v
            L[i][j] = v / dj
    return L, d


def ldl_solve(factor: tuple[list[list[ca.SX]], list[ca.SX]], b: ca.SX) -> ca.SX:
    """Solve (L D L') x = b for every column of b, given `ldl`'s factor."""
    L, d = factor
    n = len(d)
    cols = []
    for c in range(b.shape[1]):
        y = [b[i, c] for i in range(n)]
        for i in range(n):
            for k in range(i):
                y[i] = y[i] - L[i][k] * y[k]
        z = [y[i] / d[i] for i in range(n)]
        for i in reversed(range(n)):
            for k in range(i + 1, n):
                z[i] = z[i] - L[k][i] * z[k]
        cols.append(ca.vertcat(*z))
    return ca.horzcat(*cols)


def spd_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """x = A^-1 b for symmetric positive definite A."""
    return ldl_solve(ldl(A), b)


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
