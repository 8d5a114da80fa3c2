"""The law: the paper's DNN (Eq. 27, tracking; Eq. 37, state adjustment) sampled at a period H.

Both linear parts are discretised backward-Euler (implicitly), sharing nothing with forward
Euler's stability limit H zeta eig(KK') < 2, which the paper's gains break by a factor of 5 to 70
at 1 kHz:

    s+    = (I + H sigma KK')^-1 (s + H sigma r_p')            backward Euler of Eq. 26's s'
    fb    = zeta K' (I + H zeta KK')^-1 e_end                 e+ = (I + H zeta KK')^-1 e
    omega = P(fb + K' s+ + kappa)                             Eq. 27

with e_end the error predicted for the end of the period given the compensation's known deficit:
the path's point there, r_p + H r_p' + H^2/2 r_p'' (the step aims at where the path will be, not
at its first-order extrapolation), less r + H KK' s+. At the equilibrium of Eq. 27 (r = r_p,
KK's = r_p', r_p'' = 0) fb = 0 and s+ = s exactly; as H -> 0 every term tends to Eq. 27's. The
criterion's rates get the same treatment (pcvcc.controller.criterion.criterion_gains; the law
takes alpha times them, weighted_gains), and g(t) restarts every cycle_s seconds for a task that
repeats (soak: every cycle is shaped as the first).
H is the period times the input `hold`: a command that will be held for k periods (an FMU's long
communication step) is designed for k h.

Joint velocities are cut so that no joint passes its URDF limit within the period, and omega
never leaves [omega_min, omega_max].
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.controller import criterion, linalg
from pcvcc.controller.faults import INPUT_LIMIT


@dataclass(frozen=True)
class LawOut:
    """What the law hands on (SX expressions).

    Attributes:
        omega: the velocity wanted over the period, inside its box (n) [rad/s].
        omega_ff: its part that carries no measurement (n) [rad/s]: tracking, the path's
            feed-forward K's+ and the criterion's null-space motion; adjust, K's+. The rest,
            omega - omega_ff, is the feedback on the estimate (pcvcc.controller.command).
        lo, hi: the box this period (n) [rad/s].
        s_new: the auxiliary state after the period (6).
        err: |r_p - r| of the estimate [m] (0 where it is not finite).
        r, s_l: the hands' points (6) and the left mount point (3) of the estimate [m].
        singular: 1 when a pivot of KK''s LDL' fell below kkt_floor (then raised: a damped solve).
        path_ok: 1 when the path inputs are finite and within the input limit.
        ok: 1 when the law's results are finite.
    """

    omega: ca.SX
    omega_ff: ca.SX
    lo: ca.SX
    hi: ca.SX
    s_new: ca.SX
    err: ca.SX
    r: ca.SX
    s_l: ca.SX
    singular: ca.SX
    path_ok: ca.SX
    ok: ca.SX


def velocity_bounds(q: ca.SX, P: dict, m: int, H: ca.SX) -> tuple[ca.SX, ca.SX]:
    """omega's box this period: the configured bounds, with the joints' cut so that theta + H omega
    stays inside [theta_min, theta_max] (the paper bounds only velocities). Both ends are clamped
    into the configured box, so lo <= hi and omega never leaves it, even from outside a limit."""
    lo, hi = P["omega_min"], P["omega_max"]
    theta = q[5:5 + 2 * m]
    j_lo = linalg.clamp((P["theta_min"] - theta) / H, lo[2:], hi[2:])
    j_hi = linalg.clamp((P["theta_max"] - theta) / H, lo[2:], hi[2:])
    return ca.vertcat(lo[0:2], j_lo), ca.vertcat(hi[0:2], j_hi)


def cycle_time(t: ca.SX, P: dict, h: float) -> ca.SX:
    """The time within the task's cycle: t, or t modulo cycle_s when the task repeats (by floor:
    a tenth of fmod's instructions on a Cortex-M4F)."""
    cycle = ca.fmax(P["cycle_s"], h)
    # the cycles passed times a 0/1 flag rather than a select (a select costs four operations): for a
    # task that does not repeat they are finite (the cycle is at least h) and t - 0 is t to the bit
    return t - (P["cycle_s"] > 0) * (cycle * ca.floor(t / cycle))


def law(solver: str, t: ca.SX, q: ca.SX, s: ca.SX, r_p: ca.SX, dr_p: ca.SX, ddr_p: ca.SX, P: dict, model,
        h: float, H: ca.SX) -> LawOut:
    """The sampled Eq. 27 ("tracking") or Eq. 37 ("adjust") at the estimate q (module docstring).

    Args:
        t [s], s (6), r_p (6) [m], dr_p (6) [m/s], ddr_p (6) [m/s^2]: the step's inputs.
        q: the estimate of the configuration now (nq).
        P: the parameters, unpacked.
        model: the robot's RobotModel.
        h: the control period [s]; H: the period this command is designed for [s].
    """
    m = model.m
    r, K, s_l, _ = model.kinematics(q)   # C: least_squares_L_turned below
    A = linalg.gram(K)
    eye = ca.SX.eye(6)
    # K^+ = K'(KK')^-1 (Eq. 21) from one LDL' of KK' whose pivots are raised to kkt_floor: a sound
    # K is solved exactly, a nearly singular one damped, and a raised pivot is the singular test.
    # All three 6x6 systems share KK''s structure: a hand's z row is coupled to its own arm only
    # (no platform column), so taken first (order [2, 5, 0, 1, 3, 4]) their factors fill in no
    # zero; the solutions are the same
    order = linalg.fill_reducing_order(A)
    factor = linalg.ldl(A, P["kkt_floor"], order)
    singular = linalg.pivots_below(factor, P["kkt_floor"])
    # alpha L (Eqs. 18, 20) with alpha in the criterion's rates: L is linear in I, and alpha k's
    # hold factor is (1 - exp(-H alpha k)) / H (pcvcc.controller.criterion.weighted_gains)
    aI = criterion.weighted_vector(cycle_time(t, P, h), q, s_l, P, m, H)     # alpha times Eq. 18
    # C2 turns with the heading (C2 = R(mu) C0): W'W's wheel block is a constant of sign(b)
    C0 = np.asarray(model.C(np.zeros(model.nq)))
    aL = criterion.least_squares_L_turned(ca.cos(q[2]), ca.sin(q[2]), C0, P["b"], aI)   # alpha times Eq. 20
    e = r_p - r
    hs = H * P["sigma"]
    if solver == "tracking":
        # (I + H sigma KK') s+ = s + H sigma r_p' divided through by H sigma: KK' enters unscaled
        # (its 21 entries are not multiplied by the gain), the same system (sigma > 0: e_end below
        # divides by it)
        w = 1 / hs
        s_new = linalg.spd_solve(A + w * eye, w * s + dr_p, order)
        # r_p' - KK's+ is (s+ - s) / (H sigma) by the line above: the compensation's deficit; the
        # path's curvature over the period is H^2/2 r_p''
        e_end = e + (s_new - s) / P["sigma"] + (H * H / 2) * ddr_p
        # fb = zeta (I + H zeta KK')^-1 e_end = (KK' + I / (H zeta))^-1 e_end / H, divided through
        # likewise (zeta = 0: an infinite diagonal, a factor of zeros and infinite pivots, fb = 0)
        fb = linalg.spd_solve(A + eye / (H * P["zeta"]), e_end / H, order)
        # omega = K' fb + K's+ + kappa (Eqs. 21, 27), kappa = alpha (I - K^+ K) L. The
        # feed-forward omega_ff (pcvcc.controller.command: the servo model's full lead, never
        # cut) is K's+ (the path's rate, Eq. 26) and the criterion's null-space motion: a motion
        # the robot must make (how the platform and the arms share the path, small gains towards
        # the targets), which the feedback's cut would take away; the feedback is K' fb, on the
        # estimate's task error (docs/actuators.md, "The command")
        omega_ff = K.T @ (s_new - linalg.ldl_solve(factor, K @ aL)) + aL
        u = omega_ff + K.T @ fb
    else:
        s_new = linalg.spd_solve(eye + hs * A, s, order)                            # Eq. 37's s' = -sigma KK's
        u = K.T @ s_new + aL
        # the auxiliary state's part (Eq. 26); the criterion drives the joints to their targets
        # from the estimate here, a feedback
        omega_ff = K.T @ s_new
    lo, hi = velocity_bounds(q, P, m, H)
    err = ca.norm_2(e)
    # u's finiteness covers s+'s: every entry of s+ reaches some entry of u = K'(... + s+ ...) + alpha L
    # through a structural entry of K (inf times 0 is NaN), and NaN and inf survive every sum
    ok = linalg.finite(ca.sum1(u))
    return LawOut(omega=linalg.clamp(u, lo, hi), omega_ff=omega_ff, lo=lo, hi=hi, s_new=s_new,
                  err=ca.if_else(linalg.finite(err), err, 0), r=r, s_l=s_l, singular=singular,
                  path_ok=linalg.within(INPUT_LIMIT, r_p, dr_p, ddr_p), ok=ok)
