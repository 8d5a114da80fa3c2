"""A path of the user's own (kinds "waypoints" and "csv") as a table of segments and one lookup.

Each hand's rows (t, offset from its start) become one row of constants per segment: the
minimum-jerk segments' start, length, offset and step, or the clamped C2 spline's polynomial
coefficients, with a last row that holds the hand at its last point. Both hands' tables are
joined on the union of their knots (a hand's columns repeat where only the other hand has a
knot), so that one lookup finds the row of both: a binary search of the knots, O(log N), then
the one segment's polynomial (SX, the path's `<name>_segment` Function). The path is an MX
Function: t -> low(knots, t) -> the table's row -> the segment Function. CasADi evaluates it so
in Python; in C the search and the row's address are written by pcvcc.codegen.path_lookup
and the segment Function is CasADi's C, so both compute the same operations to the bit, and a
900-segment recording costs about what a 3-segment path does.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pcvcc.config.schema import PathSpec

# The table's widths: [t_k, T_k, w_k (3), step_k (3)] and [t_k, c0, c1, c2, c3 (3 each)].
WIDTH = {"min-jerk": 8, "spline": 13}


def min_jerk(t: ca.SX, duration: float) -> ca.SX:
    """tau(t) in [0, 1]: 10u^3 - 15u^4 + 6u^5, u = t/T clipped; rest-to-rest to second order."""
    u = ca.fmin(ca.fmax(t / duration, 0), 1)
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def min_jerk_table(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One hand's minimum-jerk segments through its waypoints rows = [[t, x, y, z], ...] (the first
    at t = 0, offset 0), as a table of one row per segment, [t_k, T_k, w_k (3), step_k (3)]: on
    [t_k, t_k+1] the offset is w_k + step_k tau((t - t_k) / T_k) (min_jerk: it rests at both
    ends), T_k = t_k+1 - t_k, step_k = w_k+1 - w_k. w_k is the sum of the steps before it, in
    order (not the waypoint itself), so that each offset is the sum
    sum_k (w_k - w_k-1) tau_k(t) of the segments' terms to the bit: a segment t has passed adds
    its step exactly (tau = 1), one to come exactly 0. A last row [t_N, 1, w_N, 0] holds the hand
    at its last point.

    Returns:
        knots (N + 1,) [s], each row's start, and the table (N + 1, 8).
    """
    w = np.zeros(3)
    table = []
    for k in range(1, len(rows)):
        step = rows[k, 1:] - rows[k - 1, 1:]
        table.append(np.r_[rows[k - 1, 0], rows[k, 0] - rows[k - 1, 0], w, step])
        if np.any(step):   # a rest adds nothing (the sum keeps its bits)
            w = w + step
    table.append(np.r_[rows[-1, 0], 1.0, w, np.zeros(3)])
    return rows[:, 0].copy(), np.array(table)


def clamped_spline(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The C2 cubic spline through rows = [[t, x, y, z], ...] that starts and ends at rest (zero
    velocity at both ends: the robot starts still), as each segment's local polynomial.

    The slopes m_i solve the tridiagonal system h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1}
    = 3 (h_i d_{i-1} + h_{i-1} d_i) (d_i: the segment's mean slope), m_0 = m_N = 0, by the Thomas
    algorithm in plain IEEE arithmetic: the same rows give the same bits on any machine (the
    coefficients become the generated C's constants). Diagonally dominant: no pivoting needed.

    Returns:
        knots (N + 1,) [s] and coefficients (N, 4, 3): on [t_k, t_k+1], with u = t - t_k,
        p(u) = c0 + u (c1 + u (c2 + u c3)).
    """
    t, y = rows[:, 0], rows[:, 1:]
    n = len(t) - 1
    h = np.diff(t)
    d = np.diff(y, axis=0) / h[:, None]
    slope = np.zeros_like(y)
    if n > 1:
        # interior unknowns m_1 .. m_{n-1}: sub, main, super diagonals and the right-hand side
        sub, main, sup = h[1:n].copy(), 2 * (h[:n - 1] + h[1:n]), h[:n - 1].copy()
        rhs = 3 * (h[1:n, None] * d[:n - 1] + h[:n - 1, None] * d[1:n])
        for i in range(1, n - 1):
            w = sub[i] / main[i - 1]
            main[i] = main[i] - w * sup[i - 1]
            rhs[i] = rhs[i] - w * rhs[i - 1]
        m = np.zeros_like(rhs)
        m[-1] = rhs[-1] / main[-1]
        for i in range(n - 3, -1, -1):
            m[i] = (rhs[i] - sup[i] * m[i + 1]) / main[i]
        slope[1:n] = m
    c2 = (3 * d - 2 * slope[:-1] - slope[1:]) / h[:, None]
    c3 = (slope[:-1] + slope[1:] - 2 * d) / h[:, None] ** 2
    return t, np.stack([y[:-1], slope[:-1], c2, c3], axis=1)


def spline_table(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One hand's clamped spline through its rows (clamped_spline) as a table of one row per
    segment, [t_k, c0 (3), c1 (3), c2 (3), c3 (3)], and a last row [t_N, p_N, 0 ...] that holds
    the hand at its last point, exactly (p_N + u 0 = p_N), with zero velocity and acceleration.

    Returns:
        knots (N + 1,) [s], each row's start, and the table (N + 1, 13).
    """
    knots, coef = clamped_spline(rows)
    table = np.zeros((len(knots), 13))
    table[:, 0] = knots
    table[:-1, 1:] = coef.reshape(len(coef), 12)
    table[-1, 1:4] = rows[-1, 1:]
    return knots, table


def hand_table(rows: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """One hand's knots and table (min_jerk_table or spline_table)."""
    return min_jerk_table(rows) if kind == "min-jerk" else spline_table(rows)


def joint_table(hands: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Hands' (knots, table) joined on the union of their knots: row i holds, for each hand, its
    row of the segment that contains [u_i, u_i+1) (the last of its knots at or before u_i)."""
    union = np.unique(np.concatenate([knots for knots, _ in hands]))
    cols = [table[np.searchsorted(knots, union, side="right") - 1] for knots, table in hands]
    return union, np.hstack(cols)


def segment_values(kind: str, t: ca.SX, row: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """One hand's offset, velocity and acceleration (3 each) on the segment of `row` (a table
    row of `kind`), in the segment's own time u = t - t_k."""
    if kind == "min-jerk":
        pos = row[2:5] + row[5:8] * min_jerk(t - row[0], row[1])
        vel = ca.jacobian(pos, t)
        return pos, vel, ca.jacobian(vel, t)
    u = t - row[0]
    c = [row[1 + 3 * j:4 + 3 * j] for j in range(4)]
    pos = c[0] + u * (c[1] + u * (c[2] + u * c[3]))
    vel = c[1] + u * (2 * c[2] + u * (3 * c[3]))
    return pos, vel, 2 * c[2] + u * (6 * c[3])


def table_row(t: ca.MX, knots: np.ndarray, table: np.ndarray) -> ca.MX:
    """The row of `table` for the segment t is in: row k for knots[k] <= t < knots[k+1], row 0
    before the first knot, the last row from the last knot on.

    A binary search of the knots (CasADi's low, lookup_mode "binary": O(log N) comparisons) and a
    read of that row (a parametric index into the table, one constant array). The grid is the
    knots and one more past the last, so that the search's last interval is the last row's."""
    grid = np.r_[knots, knots[-1] + 1.0]
    k = ca.low(ca.DM(grid), t, {"lookup_mode": "binary"})
    width = table.shape[1]
    return ca.MX(ca.DM(table.ravel()))[k * width + ca.DM(np.arange(width))]


def own_path(spec: PathSpec, r0: np.ndarray, name: str) -> ca.Function:
    """t -> (r_p, dr_p, ddr_p) of a path of the user's own: each hand's rows (t, offset) from its
    start r0, times path.scale, by minimum-jerk segments or the clamped spline; a hand whose
    only row is its start stays there. An MX Function of one lookup and one call of the segment
    Function `<name>_segment` (t, row) -> the same three outputs; an SX Function when neither
    hand moves."""
    hands = [np.asarray(rows, dtype=float) for rows in (spec.l, spec.r)]
    kind = "min-jerk" if spec.kind == "waypoints" and spec.interp == "min-jerk" else "spline"
    moving = [h for h, rows in enumerate(hands) if len(rows) > 1]
    # hands on the same rows (a box carried with both) share their columns and their arithmetic
    distinct = [h for h in moving if not any(np.array_equal(hands[h], hands[g]) for g in moving if g < h)]
    t = ca.SX.sym("t")
    knots, table = joint_table([hand_table(hands[h], kind) for h in distinct]) if moving else (None, np.zeros((1, 0)))
    row = ca.SX.sym("row", table.shape[1])
    parts = [(ca.SX.zeros(3),) * 3] * 2
    for j, h in enumerate(distinct):
        values = segment_values(kind, t, row[j * WIDTH[kind]:(j + 1) * WIDTH[kind]])
        for same in (g for g in moving if np.array_equal(hands[g], hands[h])):
            parts[same] = values
    r_p = ca.DM(r0) + spec.scale * ca.vertcat(parts[0][0], parts[1][0])
    dr_p, ddr_p = (spec.scale * ca.vertcat(parts[0][j], parts[1][j]) for j in (1, 2))
    names = (["t"], ["r_p", "dr_p", "ddr_p"])
    if not moving:
        return ca.Function(name, [t], [r_p, dr_p, ddr_p], *names)
    segment = ca.Function(f"{name}_segment", [t, row], [r_p, dr_p, ddr_p], ["t", "row"], names[1])
    t_mx = ca.MX.sym("t")
    return ca.Function(name, [t_mx], segment(t_mx, table_row(t_mx, knots, table)), *names)
