"""The controller step at a fixed period h: the DNN of Eq. 27 (or 37) sampled for firmware.

Both linear parts are discretised backward-Euler (implicitly), sharing nothing with forward
Euler's stability limit h zeta eig(KK') < 2, which the paper's gains break by a factor of 5 to 70
at 1 kHz:

    s+    = (I + h sigma KK')^-1 (s + h sigma r_p')            backward Euler of Eq. 26's s'
    fb    = zeta K' (I + h zeta KK')^-1 e_pred                e+ = (I + h zeta KK')^-1 e
    omega = P(fb + K' s+ + kappa)                             Eq. 27

with e_pred = (r_p - r) + h (r_p' - KK' s+), the error predicted for the end of the hold given
the compensation's known deficit. At the equilibrium of Eq. 27 (r = r_p, KK's = r_p') fb = 0
and s+ = s exactly; as h -> 0 every term tends to Eq. 27's. The criterion's rates get the same
treatment (criterion_gains).

Around the law, the step keeps the robot safe on bad input (the paper is silent on faults):
- an input that is not finite: omega = 0, s kept, FAULT_INPUT;
- no fresh measurement (the sequence counter `seq` unchanged) for `stale_periods` periods:
  omega = 0, s kept, FAULT_STALE;
- parameters that make no sense (bounds not around 0, negative gains): omega = 0, FAULT_PARAM;
- KK' with an eigenvalue below `kkt_floor`: K^+ is damped (KK' + floor I), FAULT_SINGULAR,
  the robot keeps moving;
- a computation that overflows anyway (inputs near 1e300): omega = 0, s kept, FAULT_OVERFLOW.
Joint velocities are cut so that no joint passes its URDF limit within the period, and omega
never leaves [omega_min, omega_max].
"""

from __future__ import annotations

import casadi as ca

from pcvcc.controller import criterion, linalg
from pcvcc.controller.dnn import law_symbols
from pcvcc.controller.params import ParamLayout

STEP_INPUTS = ["t", "q", "s", "r_p", "dr_p", "p", "seq", "mon"]
STEP_OUTPUTS = ["omega", "s_next", "mon_next", "fault", "track_err", "active", "r", "s_l"]

# fault bits of the `fault` output
FAULT_INPUT = 1      # an input was NaN or infinite: stopped
FAULT_SINGULAR = 2   # KK' near singular: damped solve, still moving
FAULT_STALE = 4      # the measurement did not advance for stale_periods periods: stopped
FAULT_PARAM = 8      # the parameter vector is inconsistent: stopped
FAULT_OVERFLOW = 16  # finite inputs so large that the step overflowed: stopped
FAULT_BITS = {"input": FAULT_INPUT, "singular": FAULT_SINGULAR, "stale": FAULT_STALE,
              "param": FAULT_PARAM, "overflow": FAULT_OVERFLOW}
# each fault in words, for messages (generated into the config header for the C runtime)
FAULT_WORDS = {"input": "non-finite input", "singular": "K near singular", "stale": "stale sensor",
               "param": "bad parameters", "overflow": "overflow"}
STOPPING_FAULTS = FAULT_INPUT | FAULT_STALE | FAULT_PARAM | FAULT_OVERFLOW

_DBL_MAX = 1.7976931348623157e308


def _finite(x: ca.SX) -> ca.SX:
    """1 where x is finite, 0 for NaN or +-inf: |x| <= DBL_MAX is false for both (NaN compares
    false). A clamp is no check: C's fmin/fmax return the other operand when one is NaN."""
    return ca.fabs(x) <= _DBL_MAX


def _all_finite(*parts: ca.SX) -> ca.SX:
    """1 when every entry of every part is finite. One sum serves them all: NaN or inf anywhere
    makes it non-finite (two huge entries overflowing it only err on the safe side)."""
    return _finite(sum(ca.sum1(ca.vec(x)) for x in parts))


def _params_consistent(P: dict[str, ca.SX]) -> ca.SX:
    lo, hi = P["omega_min"], P["omega_max"]
    ok = [ca.logic_and(lo[i] <= 0, hi[i] >= 0) for i in range(lo.shape[0])]
    ok += [P[k] >= 0 for k in ("zeta", "sigma", "alpha", "lambda1", "lambda2", "lambda3")]
    ok += [P["kkt_floor"] > 0, P["stale_periods"] >= 1]
    ok += [P["theta_min"][i] <= P["theta_max"][i] for i in range(P["theta_min"].shape[0])]
    out = ok[0]
    for c in ok[1:]:
        out = ca.logic_and(out, c)
    return out


def _velocity_bounds(q: ca.SX, P: dict[str, ca.SX], m: int, h: float) -> tuple[ca.SX, ca.SX]:
    """omega's box this period: the configured bounds, with the joints' cut so that theta + h omega
    stays inside [theta_min, theta_max] (the paper bounds only velocities). Both ends are clamped
    into the configured box, so lo <= hi and omega never leaves it, even from outside a limit."""
    lo, hi = P["omega_min"], P["omega_max"]
    theta = q[5:5 + 2 * m]
    j_lo = linalg.clamp((P["theta_min"] - theta) / h, lo[2:], hi[2:])
    j_hi = linalg.clamp((P["theta_max"] - theta) / h, lo[2:], hi[2:])
    return ca.vertcat(lo[0:2], j_lo), ca.vertcat(hi[0:2], j_hi)


def _near_singular(A: ca.SX, floor: ca.SX) -> ca.SX:
    """1 when KK' has an eigenvalue below `floor`, exactly: A - floor I is then not positive
    definite, which its LDL' factorisation shows as a pivot that is not > 0 (a NaN pivot after a
    zero one counts too, since NaN > 0 is false)."""
    _, d = linalg.ldl(A - floor * ca.SX.eye(A.shape[0]))
    bad = ca.logic_not(d[0] > 0)
    for dj in d[1:]:
        bad = ca.logic_or(bad, ca.logic_not(dj > 0))
    return bad


def controller_step(model, layout: ParamLayout, h: float, solver: str = "tracking",
                    name: str | None = None) -> ca.Function:
    """The sampled law as a Function of (t, q, s, r_p, dr_p, p, seq, mon).

    Args:
        model: the robot's RobotModel.
        layout: the parameter vector's layout.
        h: control period [s].
        solver: "tracking" (Eq. 27) or "adjust" (Eq. 37, no end-effector task).
        name: the Function's name (default "step_<solver>").

    Inputs: t [s]; q (5+2m) measured configuration; s (6) solver state; r_p (6) [m], dr_p (6)
    [m/s] desired path; p the parameter vector (ParamLayout); seq the measurement's sequence
    counter (it must change whenever q is fresh); mon (2) the monitor state (last seq, periods
    without a fresh one), zeros at start.

    Outputs: omega (2+2m) [rad/s]; s_next (6); mon_next (2); fault (FAULT_* bits, 0 when
    healthy); track_err = norm(r_p - r) [m]; active (2+2m): +1 where omega sits on its upper
    bound, -1 on its lower, 0 inside; r (6) and s_l (3) [m].
    """
    if h <= 0:
        raise ValueError(f"control period must be > 0, got {h}")
    if solver not in ("tracking", "adjust"):
        raise ValueError(f"unknown solver {solver!r} (allowed: tracking, adjust)")
    t, q, s, r_p, dr_p, p = law_symbols(model, layout)
    seq = ca.SX.sym("seq")
    mon = ca.SX.sym("mon", 2)
    P = layout.unpack(p)

    r, K, s_l, C2 = model.kinematics(q)
    A = linalg.gram(K)
    eye = ca.SX.eye(6)
    singular = _near_singular(A, P["kkt_floor"])
    I = criterion.criterion_vector(t, q, s_l, P, model.m, h)
    L = criterion.least_squares_L(C2, P["b"], I)
    e = r_p - r
    hs = h * P["sigma"]
    if solver == "tracking":
        s_new = linalg.spd_solve(eye + hs * A, s + hs * dr_p)
        # r_p' - KK's+ is (s+ - s) / (h sigma) by the line above: the compensation's deficit
        e_pred = e + (s_new - s) / P["sigma"]
        # one K' product for all three terms: fb + K's+ + kappa = K'(...) + alpha L (Eq. 21, 27)
        damped = A + ca.if_else(singular, P["kkt_floor"], 0) * eye
        inner = (P["zeta"] * linalg.spd_solve(eye + h * P["zeta"] * A, e_pred) + s_new
                 - P["alpha"] * linalg.spd_solve(damped, K @ L))
        u = K.T @ inner + P["alpha"] * L
    else:
        s_new = linalg.spd_solve(eye + hs * A, s)
        u = K.T @ s_new + P["alpha"] * L
    lo, hi = _velocity_bounds(q, P, model.m, h)
    omega_new = linalg.clamp(u, lo, hi)

    # --- faults: decide, then select outputs so that nothing non-finite leaves the step -------
    inputs_ok = _all_finite(t, q, s, r_p, dr_p, p)
    mon_ok = _all_finite(mon)
    seq_ok = _finite(seq)
    last = ca.if_else(mon_ok, mon[0], 0)
    stale = ca.if_else(mon_ok, mon[1], 0)
    fresh = ca.logic_and(ca.logic_and(inputs_ok, seq_ok), seq != last)
    stale_next = ca.if_else(fresh, 0, stale + 1)
    mon_next = ca.vertcat(ca.if_else(seq_ok, seq, last), stale_next)
    params_ok = ca.logic_and(inputs_ok, _params_consistent(P))
    computed_ok = _all_finite(u, s_new)   # u, not omega: the clamp would hide a NaN
    is_stale = ca.logic_and(inputs_ok, stale_next >= P["stale_periods"])
    in_bad = ca.logic_not(ca.logic_and(ca.logic_and(inputs_ok, mon_ok), seq_ok))
    fault = (FAULT_INPUT * in_bad
             + FAULT_SINGULAR * ca.logic_and(inputs_ok, singular)
             + FAULT_STALE * is_stale
             + FAULT_PARAM * ca.logic_and(inputs_ok, ca.logic_not(params_ok))
             + FAULT_OVERFLOW * ca.logic_and(params_ok, ca.logic_not(computed_ok)))
    run = ca.logic_and(ca.logic_and(ca.logic_not(in_bad), ca.logic_not(is_stale)),
                       ca.logic_and(params_ok, computed_ok))
    s_kept = ca.if_else(_all_finite(s), s, 0)   # a stopped step keeps s, unless s is the fault
    err = ca.norm_2(e)
    outputs = [
        ca.if_else(run, omega_new, 0),
        ca.if_else(run, s_new, s_kept),
        mon_next,
        fault,
        ca.if_else(_finite(err), err, 0),
        ca.if_else(run, ca.if_else(u >= hi, 1, 0) - ca.if_else(u <= lo, 1, 0), 0),
        ca.if_else(inputs_ok, r, 0),
        ca.if_else(inputs_ok, s_l, 0),
    ]
    return ca.Function(name or f"step_{solver}", [t, q, s, r_p, dr_p, p, seq, mon], outputs,
                       STEP_INPUTS, STEP_OUTPUTS)
