"""Small dense linear algebra written out in SX, so that the generated C is straight-line code.

CasADi's generic `solve` on SX builds a QR factorisation that does not know the matrix is
symmetric positive definite; an LDL' factorisation of the 6x6 KK' is cheaper and needs no sqrt.
"""

from __future__ import annotations

import casadi as ca


def ldl(A: ca.SX, floor: ca.SX | None = None, order: list[int] | None = None) -> tuple[list[list[ca.SX]], list[ca.SX]]:
    """LDL' factorisation of a symmetric positive definite matrix (lower triangle is read).

    The column before scaling, `U[i][j] = L[i][j] d[j]`, is kept, so every update term
    `L[i][k] d[k] L[j][k]` is one product `L[i][k] U[j][k]` instead of two (exact in meaning).

    With a `floor`, every pivot is raised to at least floor as it is computed (a modified LDL'):
    the factor is then that of A + E for a diagonal E >= 0, zero when no pivot was below the
    floor, so that a nearly singular A is solved damped and a sound one exactly, with one
    factorisation. `pivots_below` tells which case it was.

    With an `order` (a permutation of A's rows), the factor is that of A's rows and columns taken
    in that order, P A P' = L D L'; `ldl_solve` permutes the right-hand side and the solution
    back, so the solution is A's. An order from `fill_reducing_order` keeps L as sparse as A's
    structural zeros allow (exact zeros of SX cost nothing), with the same solution.

    A reciprocal per pivot (v * (1 / d) instead of v / d, 61 divisions instead of 104 in the
    tracking step) was measured and left out: CasADi's on-the-fly simplification then no longer
    shares work between the step's factors, 46 more operations per solve, and on the emulated
    Cortex-M7 and M4F the step took 225 and 239 more instructions (5850 against 5625, 6117
    against 5878).

    Returns:
        (L, d): unit lower-triangular factor as nested lists (`L[i][j]`, j < i) and the diagonal d
        (with a floor: the raised pivots; the raw ones are in d.raw; the order in d.order).
    """
    n = A.shape[0]
    order = list(range(n)) if order is None else list(order)
    L: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]
    U: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]
    d: list[ca.SX] = [ca.SX(0)] * n
    raw: list[ca.SX] = [ca.SX(0)] * n
    for j in range(n):
        dj = A[order[j], order[j]]
        for k in range(j):
            dj = dj - L[j][k] * U[j][k]
        raw[j] = dj
        if floor is not None:
            dj = ca.fmax(dj, floor)
        d[j] = dj
        for i in range(j + 1, n):
            v = A[order[i], order[j]]
            for k in range(j):
                v = v - L[i][k] * U[j][k]
            U[i][j] = v
            L[i][j] = v / dj
    return L, _Pivots(d, raw, order)


def fill_reducing_order(A: ca.SX) -> list[int]:
    """A minimum-degree elimination order of A's structure (its entries that are not exactly 0):
    the next row eliminated is the one coupled to the fewest rows still left (the lowest index on a
    tie), so that eliminating it fills in as few zeros of the factor as a greedy choice can."""
    n = A.shape[0]
    coupled = {i: {j for j in range(n) if j != i and not ca.SX(A[i, j]).is_zero()} for i in range(n)}
    left, order = set(range(n)), []
    while left:
        i = min(left, key=lambda k: (len(coupled[k] & left), k))
        near = coupled[i] & left
        for k in near:   # eliminating i couples its neighbours with each other
            coupled[k] |= near - {k}
        order.append(i)
        left.remove(i)
    return order


class _Pivots(list):
    """The pivots an LDL' used, with the raw ones (before a floor raised them) as .raw and the
    order the rows were taken in as .order."""

    def __init__(self, used: list, raw: list, order: list[int] | None = None):
        super().__init__(used)
        self.raw = raw
        self.order = list(range(len(used))) if order is None else order


def pivots_below(factor: tuple[list[list[ca.SX]], list[ca.SX]], floor: ca.SX) -> ca.SX:
    """1 when a raw pivot of a floored factorisation was below `floor`: the matrix is then nearly
    singular by that measure (a NaN pivot is not counted: the law's finiteness check stops it)."""
    # the smallest raw pivot against the floor: one comparison (C's fmin and CasADi's pass a NaN
    # over for the other operand, so a NaN pivot is not counted, as by a comparison of its own)
    smallest = factor[1].raw[0]
    for dj in factor[1].raw[1:]:
        smallest = ca.fmin(smallest, dj)
    return smallest < floor


def ldl_solve(factor: tuple[list[list[ca.SX]], list[ca.SX]], b: ca.SX) -> ca.SX:
    """Solve (L D L') x = b for every column of b, given `ldl`'s factor (in its order)."""
    L, d = factor
    n = len(d)
    order = getattr(d, "order", list(range(n)))
    cols = []
    for c in range(b.shape[1]):
        y = [b[order[i], c] for i in range(n)]
        for i in range(n):
            for k in range(i):
                y[i] = y[i] - L[i][k] * y[k]
        z = [y[i] / d[i] for i in range(n)]
        for i in reversed(range(n)):
            for k in range(i + 1, n):
                z[i] = z[i] - L[k][i] * z[k]
        x = [ca.SX(0)] * n
        for i in range(n):
            x[order[i]] = z[i]
        cols.append(ca.vertcat(*x))
    return ca.horzcat(*cols)


def spd_solve(A: ca.SX, b: ca.SX, order: list[int] | None = None) -> ca.SX:
    """x = A^-1 b for symmetric positive definite A (factorised in `order`, see `ldl`)."""
    return ldl_solve(ldl(A, order=order), b)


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


def all_of(conditions: list) -> ca.SX:
    """The logical and of 0/1 flags, as their product (exact; a compiled comparison costs a
    Cortex-M4F four instructions, a product one)."""
    out = conditions[0]
    for c in conditions[1:]:
        out = out * c
    return out


def any_of(conditions: list) -> ca.SX:
    """The logical or of 0/1 flags: their largest, exactly 0 or 1 (one operation fewer than their
    sum above 0; a latch read from the memory is 0 or 1 by the memory check)."""
    out = conditions[0]
    for c in conditions[1:]:
        out = ca.fmax(out, c)
    return out


def flag_not(c: ca.SX) -> ca.SX:
    """1 - c of a 0/1 flag."""
    return 1 - c


_DBL_MAX = 1.7976931348623157e308


def finite(x: ca.SX) -> ca.SX:
    """1 where x is finite, 0 for NaN or +-inf: |x| <= DBL_MAX is false for both (NaN compares
    false; a float build's DBL_MAX becomes FLT_MAX, codegen/emit.py). A clamp is no check: C's
    fmin/fmax return the other operand when one is NaN."""
    return ca.fabs(x) <= _DBL_MAX


def within(limit: float, *parts: ca.SX) -> ca.SX:
    """1 when every entry of every part is finite and within `limit` in magnitude: sum |x| <= limit
    is false for a NaN, an infinity and a huge entry alike, and a sum of magnitudes cannot cancel."""
    return sum(ca.sum1(ca.fabs(ca.vec(x))) for x in parts) <= limit
