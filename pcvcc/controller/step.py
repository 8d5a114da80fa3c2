"""The controller step at a fixed period h: the DNN of Eq. 27 (or 37) sampled for firmware.

Both linear parts are discretised backward-Euler (implicitly), sharing nothing with forward
Euler's stability limit h zeta eig(KK') < 2, which the paper's gains break by a factor of 5 to 70
at 1 kHz:

    s+    = (I + h sigma KK')^-1 (s + h sigma r_p')            backward Euler of Eq. 26's s'
    fb    = zeta K' (I + h zeta KK')^-1 (r_p - r)             e+ = (I + h zeta KK')^-1 e
    omega = P(fb + K' s+ + kappa)                             Eq. 27

At the equilibrium of Eq. 27 (r = r_p, KK's = r_p') fb = 0 and s+ = s exactly; as h -> 0 both
tend to Eq. 27's terms. The criterion's rates get the same treatment (criterion_gains).
"""

from __future__ import annotations

import casadi as ca

from . import criterion, linalg
from .params import ParamLayout

STEP_INPUTS = ["t", "q", "s", "r_p", "dr_p", "p"]
STEP_OUTPUTS = ["omega", "s_next", "track_err", "active", "r", "s_l"]


def controller_step(model, layout: ParamLayout, h: float, solver: str = "tracking",
                    name: str | None = None) -> ca.Function:
    """The sampled law as a Function (t, q, s, r_p, dr_p, p) -> (omega, s_next, track_err, active, r, s_l).

    Args:
        model: the robot's RobotModel.
        layout: the parameter vector's layout.
        h: control period [s].
        solver: "tracking" (Eq. 27) or "adjust" (Eq. 37, no end-effector task).
        name: the Function's name (default "step_<solver>").

    Outputs: omega (2+2m) [rad/s]; s_next (6); track_err = norm(r_p - r) [m]; active (2+2m):
    +1 where omega sits on its upper bound, -1 on its lower, 0 inside; r (6) and s_l (3) [m].
    """
    if h <= 0:
        raise ValueError(f"control period must be > 0, got {h}")
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", model.nq)
    s = ca.SX.sym("s", 6)
    r_p = ca.SX.sym("r_p", 6)
    dr_p = ca.SX.sym("dr_p", 6)
    p = ca.SX.sym("p", layout.size)
    P = layout.unpack(p)

    r, K, s_l, C2 = model.kinematics(q)
    A = linalg.gram(K)
    eye = ca.SX.eye(6)
    I = criterion.criterion_vector(t, q, s_l, P, model.m, h)
    L = criterion.least_squares_L(C2, P["b"], I)
    e = r_p - r
    hs = h * P["sigma"]
    if solver == "tracking":
        s_next = linalg.spd_solve(eye + hs * A, s + hs * dr_p)
        # the error predicted for the end of the hold, given the compensation's known deficit
        e_pred = e + h * (dr_p - A @ s_next)
        fb = P["zeta"] * K.T @ linalg.spd_solve(eye + h * P["zeta"] * A, e_pred)
        u = fb + K.T @ s_next + criterion.kappa(K, linalg.ldl(A), L, P["alpha"])
    elif solver == "adjust":
        s_next = linalg.spd_solve(eye + hs * A, s)
        u = K.T @ s_next + P["alpha"] * L
    else:
        raise ValueError(f"unknown solver {solver!r} (allowed: tracking, adjust)")
    lo, hi = P["omega_min"], P["omega_max"]
    omega = linalg.clamp(u, lo, hi)
    active = ca.if_else(u >= hi, 1, 0) - ca.if_else(u <= lo, 1, 0)
    return ca.Function(name or f"step_{solver}", [t, q, s, r_p, dr_p, p],
                       [omega, s_next, ca.norm_2(e), active, r, s_l], STEP_INPUTS, STEP_OUTPUTS)
