"""The tasks' desired end-effector paths r_p(t), r_p'(t), r_p''(t), symbolic in t.

The paper gives neither the "OK" curve nor the curved hexagon as equations, so they are designed
here: closed, smooth, rest-to-rest (a minimum-jerk time law gives zero velocity and acceleration
at both ends), and small enough to stay inside the arms' reach. Shapes are expressed in a
plane seen from behind the robot: horizontal axis e_h (the robot's right, -y) and an "up" axis
e_v in the plane.

A user's own path (kinds "waypoints" and "csv") is each hand's rows (t, offset from its start in
the world frame), joined by minimum-jerk segments or a clamped C2 cubic spline: symbolic in t as
well, so that it becomes the same generated C as the paper's paths in every backend.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pcvcc.config.schema import PathSpec
from pcvcc.errors import ConfigError

# "OK" as one closed stroke in a unit box (x right, y up): the O counter-clockwise from its
# right-hand point, over to the K's stem, up, down, back to the junction, out along both legs
# and home. A low-pass Fourier series of it is the smooth closed path.
_O_CENTRE, _O_RADII = (0.25, 0.5), (0.2, 0.45)
_K_STEM_X, _K_LEG_X = 0.62, 0.95
OK_HARMONICS = 8
_SAMPLES = 512
_DECIMALS = 12  # coefficients are rounded so that regenerating gives byte-identical C


def _ok_polyline() -> np.ndarray:
    ang = np.linspace(0.0, 2 * np.pi, 97)
    o = np.c_[_O_CENTRE[0] + _O_RADII[0] * np.cos(ang), _O_CENTRE[1] + _O_RADII[1] * np.sin(ang)]
    j = (_K_STEM_X, 0.5)
    k = np.array([j, (_K_STEM_X, 1.0), (_K_STEM_X, 0.0), j, (_K_LEG_X, 1.0), j, (_K_LEG_X, 0.0), j])
    return np.vstack([o, k, o[:1]])


def _resample(poly: np.ndarray, n: int) -> np.ndarray:
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    arc = np.r_[0.0, np.cumsum(seg)]
    u = np.linspace(0.0, arc[-1], n, endpoint=False)
    return np.c_[np.interp(u, arc, poly[:, 0]), np.interp(u, arc, poly[:, 1])]


def ok_coefficients() -> tuple[np.ndarray, np.ndarray]:
    """Fourier coefficients (a_k, b_k), k = 1..OK_HARMONICS, of the unit "OK" stroke, each (K, 2)."""
    pts = _resample(_ok_polyline(), _SAMPLES)
    spec = np.fft.rfft(pts, axis=0) / _SAMPLES
    k = np.arange(1, OK_HARMONICS + 1)
    a = 2 * spec[k].real
    b = -2 * spec[k].imag
    return np.round(a, _DECIMALS), np.round(b, _DECIMALS)


OWN_PATH_KINDS = ("waypoints", "csv")   # the user's own paths (PathSpec.l and .r), not the paper's


def min_jerk(t: ca.SX, duration: float) -> ca.SX:
    """tau(t) in [0, 1]: 10u^3 - 15u^4 + 6u^5, u = t/T clipped; rest-to-rest to second order."""
    u = ca.fmin(ca.fmax(t / duration, 0), 1)
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def min_jerk_waypoints(t: ca.SX, rows: np.ndarray) -> ca.SX:
    """Offset (x, y, z) [m] of one hand through its waypoints rows = [[t, x, y, z], ...] (the first
    at t = 0, offset 0), by minimum-jerk segments that rest at each waypoint:
    sum_k (w_k - w_{k-1}) tau((t - t_{k-1}) / (t_k - t_{k-1})). Each segment's time is its own
    (u in [0, 1], clipped), so a late segment is as well conditioned as the first; before a
    segment its term is exactly 0, after it exactly its step."""
    off = ca.SX.zeros(3)
    for k in range(1, len(rows)):
        step = rows[k, 1:] - rows[k - 1, 1:]
        if np.any(step):   # a rest adds nothing
            off += ca.DM(step) * min_jerk(t - rows[k - 1, 0], rows[k, 0] - rows[k - 1, 0])
    return off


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


def spline_path(t: ca.SX, rows: np.ndarray) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Offset, velocity and acceleration (x, y, z each) of one hand on the clamped spline through
    its rows (clamped_spline), resting at its last point after the last knot.

    The segment is picked without branches: each coefficient is its first segment's plus, for
    every knot t has passed, the step to the next segment's (a comparison is 0 or 1, so the
    generated C does what CasADi's evaluation does, to the bit). The polynomial runs in the
    segment's own time u = t - t_k. A spline of N segments costs about 30 N operations a call."""
    knots, coef = clamped_spline(rows)
    start = ca.DM(knots[0]) + 0 * t
    c = [ca.DM(coef[0, j]) + ca.SX.zeros(3) for j in range(4)]
    for k in range(1, len(knots) - 1):
        passed = t >= knots[k]
        start += (knots[k] - knots[k - 1]) * passed
        for j in range(4):
            step = coef[k, j] - coef[k - 1, j]
            if np.any(step):
                c[j] += ca.DM(step) * passed
    u = t - start
    pos = c[0] + u * (c[1] + u * (c[2] + u * c[3]))
    vel = c[1] + u * (2 * c[2] + u * (3 * c[3]))
    acc = 2 * c[2] + u * (6 * c[3])
    # after the last knot the hand stands at its last point, exactly (the sums of steps above
    # carry their rounding, which the cubic would grow with the time since)
    done = t >= knots[-1]
    pos = ca.if_else(done, ca.DM(rows[-1, 1:]), pos)
    vel, acc = ca.if_else(done, ca.DM.zeros(3), vel), ca.if_else(done, ca.DM.zeros(3), acc)
    return pos, vel, acc


def ok_offset(tau: ca.SX, spec: PathSpec) -> ca.SX:
    """Offset (e_h, e_v) of the "OK" stroke from its start, scaled to width x height, times the
    path's scale [m]."""
    a, b = ok_coefficients()
    off = ca.SX.zeros(2)
    for k in range(1, OK_HARMONICS + 1):
        w = 2 * np.pi * k * tau
        off += ca.DM(a[k - 1]) * (ca.cos(w) - 1) + ca.DM(b[k - 1]) * ca.sin(w)
    return off * ca.DM([spec.width * spec.scale, spec.height * spec.scale])


def _plane_point(origin: np.ndarray, e_h: np.ndarray, e_v: np.ndarray, xy: ca.SX) -> ca.SX:
    return ca.DM(origin) + ca.DM(e_h) * xy[0] + ca.DM(e_v) * xy[1]


def hexagon_frame(r0: np.ndarray, yaw_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Centre, e_h, e_v and vertex radius of the hexagon through both hands' start points.

    The paper's initial angles put the left hand 0.83 m straight above the right one: they are the
    top and bottom vertices. At yaw 0 the hexagon's plane faces forward (e_h = the robot's right);
    yaw turns it about the vertical through both vertices (negative: its left half swings forward).
    """
    top, bottom = np.asarray(r0[0:3]), np.asarray(r0[3:6])
    centre = (top + bottom) / 2
    gap = float(np.linalg.norm(top - bottom))
    if gap < 1e-3:
        raise ConfigError(f"the hexagon runs through both hands' start points, but they are only {gap:.2g} m apart",
                          value=gap, allowed="> 0.001 m")
    e_v = (top - bottom) / gap
    side = np.cross(e_v, [1.0, 0.0, 0.0])
    if np.linalg.norm(side) < 1e-3:
        raise ConfigError("the hexagon's axis (right hand's start to the left's) lies along the platform's X axis; "
                          "start the hands one above the other or side by side", value=list(e_v))
    e_right = -side / np.linalg.norm(side)
    yaw = np.radians(yaw_deg)
    e_h = np.cos(yaw) * e_right + np.sin(yaw) * np.cross(e_v, e_right)
    return centre, e_h, e_v, float(np.linalg.norm(top - bottom) / 2)


def hexagon_point(phi: ca.SX, spec: PathSpec, radius: float) -> ca.SX:
    """Curved hexagon in polar form, vertices at phi = 90 deg (top) and 270 deg (bottom):
    rho(phi) = R0 (1 - bulge cos 6 phi), R0 = R / (1 + bulge); convex for bulge < 1/35."""
    r0 = radius / (1 + spec.bulge)
    rho = r0 * (1 - spec.bulge * ca.cos(6 * phi))
    return ca.vertcat(rho * ca.cos(phi), rho * ca.sin(phi))


def path_function(spec: PathSpec, duration: float, r0: np.ndarray, name: str = "path") -> ca.Function:
    """Function t -> (r_p, dr_p, ddr_p), each 6 entries [m, m/s, m/s^2], starting at the hands'
    positions r0 (ddr_p: the step aims at the path's point at the end of each period)."""
    t = ca.SX.sym("t")
    if spec.period > 0:
        # a closed, rest-to-rest stroke repeated: smooth across the seams (min-jerk ends at rest)
        tau = min_jerk(ca.fmod(ca.fmax(t, 0), spec.period), spec.period)
    else:
        tau = min_jerk(t, duration)
    r0 = np.asarray(r0, dtype=float)
    if spec.kind in OWN_PATH_KINDS:
        return _own_path(t, spec, r0, name)
    if spec.kind == "ok":
        # both hands write the same "OK", each from where it starts, on a board in front of the
        # robot tilted `tilt` from the horizontal: across is the robot's right, up is forward-up
        tilt = np.radians(spec.tilt_deg)
        e_h, e_v = np.array([0.0, -1.0, 0.0]), np.array([np.cos(tilt), 0.0, np.sin(tilt)])
        off = ok_offset(tau, spec)
        r_p = ca.vertcat(_plane_point(r0[0:3], e_h, e_v, off), _plane_point(r0[3:6], e_h, e_v, off))
    elif spec.kind == "hexagon":
        centre, e_h, e_v, radius = hexagon_frame(r0, spec.yaw_deg)
        # left hand: top -> left side -> bottom; right hand: bottom -> right side -> top
        left = hexagon_point(np.pi / 2 + np.pi * tau, spec, radius)
        right = hexagon_point(3 * np.pi / 2 + np.pi * tau, spec, radius)
        r_p = ca.vertcat(_plane_point(centre, e_h, e_v, left), _plane_point(centre, e_h, e_v, right))
        if spec.scale != 1.0:
            # each hand's half, as an offset from its start, scaled: the halves then no longer
            # meet at the vertices, but each still starts where its hand is
            r_p = ca.DM(r0) + spec.scale * (r_p - ca.DM(r0))
    elif spec.kind == "none":
        r_p = ca.DM(r0) + 0 * t
    else:
        raise ValueError(f"unknown path kind {spec.kind!r}")
    dr_p = ca.jacobian(r_p, t)
    ddr_p = ca.jacobian(dr_p, t)
    return ca.Function(name, [t], [r_p, dr_p, ddr_p], ["t"], ["r_p", "dr_p", "ddr_p"])


def segment_text(spec: PathSpec, hand: int, t: float) -> str:
    """Which part of a path of the user's own hand `hand` (0 left, 1 right) is on at time t [s],
    for a message: its segment's times, how far it goes and which waypoints (or lines of the
    file) bound it; "" for the paper's paths."""
    if spec.kind not in OWN_PATH_KINDS:
        return ""
    rows = np.asarray((spec.l, spec.r)[hand], dtype=float)
    side = ("left", "right")[hand]
    k = int(np.searchsorted(rows[:, 0], t, side="right"))
    if k >= len(rows):
        return f"after the {side} hand's last point (t = {rows[-1, 0]:g} s)"
    a, b = rows[k - 1], rows[k]
    what = f"waypoints {k} and {k + 1}" if spec.kind == "waypoints" else \
        f"{spec.file} lines {k + 1} and {k + 2}"
    return (f"in the {side} hand's segment from t = {a[0]:g} s to t = {b[0]:g} s ({what}: "
            f"{spec.scale * np.linalg.norm(b[1:] - a[1:]):.3g} m in {b[0] - a[0]:.3g} s)")


def _own_path(t: ca.SX, spec: PathSpec, r0: np.ndarray, name: str) -> ca.Function:
    """A path of the user's own: each hand's rows (t, offset) from its start r0, by minimum-jerk
    segments or the clamped spline, times path.scale."""
    hands = [np.asarray(rows, dtype=float) for rows in (spec.l, spec.r)]
    if spec.kind == "waypoints" and spec.interp == "min-jerk":
        r_p = ca.DM(r0) + spec.scale * ca.vertcat(*(min_jerk_waypoints(t, rows) for rows in hands))
        dr_p = ca.jacobian(r_p, t)
        ddr_p = ca.jacobian(dr_p, t)
    else:
        still = (ca.SX.zeros(3),) * 3   # a hand with its start as its only point stays there
        parts = [spline_path(t, rows) if len(rows) > 1 else still for rows in hands]
        r_p = ca.DM(r0) + spec.scale * ca.vertcat(parts[0][0], parts[1][0])
        dr_p, ddr_p = (spec.scale * ca.vertcat(parts[0][j], parts[1][j]) for j in (1, 2))
    return ca.Function(name, [t], [r_p, dr_p, ddr_p], ["t"], ["r_p", "dr_p", "ddr_p"])
