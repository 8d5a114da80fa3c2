"""The PCVCC optimisation criterion: Eq. 18's rows, W (Eq. 19), L = W^+ I (Eq. 20), kappa (Eq. 21).

Sign convention: `criterion_vector` returns the right-hand side of Eq. 18, i.e. the desired
velocities -lambda g (state - target), and W omega = I (Eq. 19) asks omega to produce them. The
DNN adds +alpha (I - K^+ K) L to omega (Eq. 27), which is what drives the errors to zero.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pcvcc.controller import linalg


def criterion_gains(t: ca.SX, P: dict[str, ca.SX], h: float | ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The rows' convergence rates lambda1 g(t), lambda2, lambda3 g(t) with g = exp(t - rho).

    With a period h > 0 each rate k becomes k (1 - exp(-x)) / x, x = h alpha k: the exact
    discretisation of e' = -alpha k e, the mode the null-space term realises, so that a hold of h
    removes the fraction 1 - exp(-x) of the error instead of overshooting it. It equals k as
    h -> 0 and keeps the sampled loop stable for any gain (state adjustment asks for
    alpha lambda1 g(10) ~ 1.5e4 1/s, fifteen times what forward Euler tolerates at 1 kHz).
    """
    rates = _rates(t, P)
    if isinstance(h, (int, float)) and h <= 0:   # the continuous law (a symbolic h is a sampled one)
        return rates
    return tuple(k * _hold_factor(h * P["alpha"] * k) for k in rates)


def weighted_gains(t: ca.SX, P: dict[str, ca.SX], h: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """alpha times each sampled rate of criterion_gains (h > 0): what the law needs, alpha L (Eq. 27).

    alpha k (1 - exp(-x)) / x with x = h alpha k is (1 - exp(-x)) / h = expm1(-x) / (-h): the same
    number up to rounding, with no division by x (so no floor for x = 0, where it is 0: alpha = 0,
    the min-norm baseline, or a zero gain) and no multiplication by alpha or k afterwards: 2
    operations a rate and alpha's 14 products with L fewer (h >= the period > 0)."""
    h_alpha, minus_h = h * P["alpha"], -h
    return tuple(ca.expm1(-(h_alpha * k)) / minus_h for k in _rates(t, P))


def _rates(t: ca.SX, P: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The continuous rates lambda1 g(t), lambda2, lambda3 g(t), g = exp(t - rho)."""
    # exp(50) = 5e21 is far past where the hold factor saturates every rate at 1/(h alpha); the
    # cap keeps g finite on long runs (a one-hour soak would reach exp(3592) = inf, and inf * 0
    # errors make NaN)
    g = ca.exp(ca.fmin(t - P["rho"], G_EXPONENT_CAP))
    return (P["lambda1"] * g, P["lambda2"], P["lambda3"] * g)


def _hold_factor(x: ca.SX) -> ca.SX:
    """(1 - exp(-x)) / x = expm1(-x) / (-x) for x >= 0, its limit 1 at x = 0 (alpha = 0 is the
    min-norm baseline, a zero gain another): x is raised to HOLD_X_MIN first, where expm1(-x) is
    -x to the last bit in double and in float alike, so the quotient is 1 there without a select
    (a select costs four operations: two masked branches, a negation and their sum)."""
    x = ca.fmax(x, HOLD_X_MIN)
    return ca.expm1(-x) / -x


G_EXPONENT_CAP = 50.0
# far below any hold h alpha k that is not 0 (1 kHz, alpha = 10 and a rate of 1e-20 1/s give 1e-22),
# and a normal number in float as in double (FLT_MIN = 1.2e-38)
HOLD_X_MIN = 1e-30


def criterion_vector(t: ca.SX, q: ca.SX, s_l: ca.SX, P: dict[str, ca.SX], m: int, h: float = 0.0) -> ca.SX:
    """I of Eq. 18 (3 + 2m): desired s_l plane velocity, wheel-mode rate and joint velocities."""
    return _rows(criterion_gains(t, P, h), q, s_l, P, m)


def weighted_vector(t: ca.SX, q: ca.SX, s_l: ca.SX, P: dict[str, ca.SX], m: int, h: ca.SX) -> ca.SX:
    """alpha I of Eq. 18 sampled at the period h > 0 (weighted_gains): L is linear in I, so
    least_squares_L of it is alpha L."""
    return _rows(weighted_gains(t, P, h), q, s_l, P, m)


def _rows(rates: tuple, q: ca.SX, s_l: ca.SX, P: dict[str, ca.SX], m: int) -> ca.SX:
    """Eq. 18's rows for the rates (k1, k2, k3)."""
    k1, k2, k3 = rates
    sb = ca.sign(P["b"])
    phi_l, phi_r = q[3], q[4]
    theta_l, theta_r = q[5:5 + m], q[5 + m:5 + 2 * m]
    return -ca.vertcat(
        k1 * (s_l[0] - P["x_p"]),                     # Eq. 14
        k1 * (s_l[1] - P["y_p"]),
        k2 * (sb * phi_l + phi_r),                    # Eq. 15
        k3 * (theta_l - P["theta_lp"]),               # Eq. 16
        k3 * (theta_r - P["theta_rp"]),               # Eq. 17
    )


def W_matrix(C2: ca.SX, b: ca.SX, m: int) -> ca.SX:
    """W of Eq. 19, (3 + 2m) x (2 + 2m): C's x, y rows of s_l, [sign(b), 1], and I_2m."""
    top = ca.vertcat(C2, ca.horzcat(ca.sign(b), 1))
    return ca.vertcat(ca.horzcat(top, ca.SX.zeros(3, 2 * m)),
                      ca.horzcat(ca.SX.zeros(2 * m, 2), ca.SX.eye(2 * m)))


def least_squares_L(C2: ca.SX, b: ca.SX, I: ca.SX) -> ca.SX:
    """L = (W'W)^-1 W' I (Eq. 20), in closed form.

    W's identity block makes W'W block-diagonal, so the joint part of L is I's joint rows and
    only the 2x2 wheel block needs a solve: (C2'C2 + s s') x = C2' I[0:2] + s I[2], s = [sign b, 1].
    """
    sv = ca.vertcat(ca.sign(b), 1)
    # M is symmetric: its off-diagonal entry once
    m00 = ca.dot(C2[:, 0], C2[:, 0]) + sv[0] * sv[0]
    m01 = ca.dot(C2[:, 0], C2[:, 1]) + sv[0]
    m11 = ca.dot(C2[:, 1], C2[:, 1]) + 1
    rhs = C2.T @ I[0:2] + sv * I[2]
    return _with_wheels(m00, m01, m11, rhs[0], rhs[1], I)


def least_squares_L_turned(c: ca.SX, s: ca.SX, C0: np.ndarray, b: ca.SX, I: ca.SX) -> ca.SX:
    """least_squares_L for C2 = R(mu) C0, R(mu) the heading's rotation (cosine c, sine s) and C0
    the constant C2 at mu = 0: the mount point's velocity per wheel rate turns with the platform
    (pcvcc.model.robot), so C2'C2 = C0'C0 is a constant and W'W's wheel block depends on sign(b)
    alone, and C2' I[0:2] = C0' (R(mu)' I[0:2]). The same solution as least_squares_L, up to
    rounding (its C2'C2 equals C0'C0 only so), in fewer operations."""
    sb = ca.sign(b)
    G = C0.T @ C0
    m00, m01, m11 = G[0, 0] + sb * sb, G[0, 1] + sb, G[1, 1] + 1.0
    x0, x1 = c * I[0] + s * I[1], c * I[1] - s * I[0]   # R(mu)' I[0:2]
    # C0's entries as constants: an exact 0 drops out of its product
    rhs0 = float(C0[0, 0]) * x0 + float(C0[1, 0]) * x1 + sb * I[2]
    rhs1 = float(C0[0, 1]) * x0 + float(C0[1, 1]) * x1 + I[2]
    return _with_wheels(m00, m01, m11, rhs0, rhs1, I)


def _with_wheels(m00, m01, m11, rhs0, rhs1, I: ca.SX) -> ca.SX:
    """L: the wheel block's 2x2 symmetric solve [m00 m01; m01 m11] x = rhs by Cramer's rule, then
    I's joint rows (W'W's identity block)."""
    det = m00 * m11 - m01 * m01
    wheels = ca.vertcat(m11 * rhs0 - m01 * rhs1, m00 * rhs1 - m01 * rhs0) / det
    return ca.vertcat(wheels, I[3:])


def kappa(K: ca.SX, KKt_factor, L: ca.SX, alpha: ca.SX) -> ca.SX:
    """kappa = alpha (I - K^+ K) L with K^+ = K'(KK')^-1 (Eq. 21), using a factor of KK'."""
    return alpha * (L - K.T @ linalg.ldl_solve(KKt_factor, K @ L))
