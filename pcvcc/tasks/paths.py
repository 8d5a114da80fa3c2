"""The tasks' desired end-effector paths r_p(t), r_p'(t), r_p''(t), symbolic in t.

The paper gives neither the "OK" curve nor the curved hexagon as equations, so they are designed
here: closed, smooth, rest-to-rest (a minimum-jerk time law gives zero velocity and acceleration
at both ends), and small enough to stay inside the arms' reach. Shapes are expressed in a
plane seen from behind the robot: horizontal axis e_h (the robot's right, -y) and an "up" axis
e_v in the plane.

A user's own path (kinds "waypoints" and "csv") is each hand's rows (t, offset from its start in
the world frame), joined by minimum-jerk segments or a clamped C2 cubic spline, as a table of
segments and a lookup (pcvcc.tasks.segments): one segment is evaluated per call, however long
the path, in every backend.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pcvcc.config.schema import PathSpec
from pcvcc.errors import ConfigError
from pcvcc.tasks.segments import clamped_spline, min_jerk, own_path  # noqa: F401 (clamped_spline: the API)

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
        return own_path(spec, r0, name)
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
