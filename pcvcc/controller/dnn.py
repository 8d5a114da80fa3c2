"""The DNN solver of Section 4 as continuous-time right-hand sides.

Eq. 27 (tracking):  omega = P(zeta K'(r_p - r) + K's + kappa),  s' = sigma (r_p' - KK's)
Eq. 37 (state adjustment, the notes' stable sign):  omega = P(K's + alpha L),  s' = -sigma KK's
"""

from __future__ import annotations

import casadi as ca

from pcvcc.controller import criterion, linalg
from pcvcc.controller.params import ParamLayout


def law_symbols(model, layout: ParamLayout) -> tuple[ca.SX, ...]:
    """The inputs shared by the DNN and the sampled step: t, q, s, r_p, dr_p, p."""
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", model.nq)
    s = ca.SX.sym("s", 6)
    r_p = ca.SX.sym("r_p", 6)
    dr_p = ca.SX.sym("dr_p", 6)
    p = ca.SX.sym("p", layout.size)
    return t, q, s, r_p, dr_p, p


def dnn_rhs(model, layout: ParamLayout, solver: str = "tracking") -> ca.Function:
    """Function (t, q, s, r_p, dr_p, p) -> (omega, ds) of Eq. 27 ("tracking") or Eq. 37 ("adjust")."""
    t, q, s, r_p, dr_p, p = law_symbols(model, layout)
    P = layout.unpack(p)
    r, K, s_l, C2 = model.kinematics(q)
    A = K @ K.T
    I = criterion.criterion_vector(t, q, s_l, P, model.m)
    L = criterion.least_squares_L(C2, P["b"], I)
    if solver == "tracking":
        kap = criterion.kappa(K, linalg.ldl(A), L, P["alpha"])
        u = P["zeta"] * K.T @ (r_p - r) + K.T @ s + kap
        ds = P["sigma"] * (dr_p - A @ s)
    else:
        u = K.T @ s + P["alpha"] * L
        ds = -P["sigma"] * A @ s
    omega = linalg.clamp(u, P["omega_min"], P["omega_max"])
    return ca.Function(f"dnn_{solver}", [t, q, s, r_p, dr_p, p], [omega, ds],
                       ["t", "q", "s", "r_p", "dr_p", "p"], ["omega", "ds"])
