"""The rule that picks the estimator gain when the config leaves it "auto" (docs/sensors.md, "The
law on a real robot's plant").

A scalar model of the sampled loop: the plant integrates its servo's velocity, x+ = x + h v, the
servo lags its command u with time constant tau, and the measurement arrives D periods old. The
step predicts over the d periods it is told (its own commands through its lag model tau_c),
corrects its estimate by G times the innovation, and commands the velocity -c x_hat / h through
the step's lag compensation (c = h zeta lambda / (1 + h zeta lambda), the share of the error the
implicit feedback removes in one period: about 0.99 with the paper's gains at 1 kHz). With D = d and tau = tau_c the loop is
exact for any G; a plant one period slower than told turns the predictor's missed motion into a
delay in the loop, which at c = 0.99 and G = 1 is unstable for d >= 1 (spectral radius 1.3). A
smaller G lets the model carry the estimate and the measurement correct it slowly, which keeps the
mismatched loop stable. The rule is minimax: of CANDIDATES, the gain whose worst mismatched loop
(one period more delay than told, or a servo twice as slow, over the feedback shares COVERED_C)
decays fastest, the largest of those within SLACK of it. With nothing configured (no delay, no
lag) it keeps the paper's law, G = 1.
"""

from __future__ import annotations

import math

import numpy as np

CANDIDATES = (1.0, 0.7, 0.5, 0.3, 0.2, 0.1)
COVERED_C = (0.5, 0.9, 0.99)   # feedback shares of the paper's gains over KK''s eigenvalues
SLACK = 0.01                   # spectral radii this close count as equal: the larger gain wins


def loop_matrices(c: float, gain: float, told_delay: int, delay: int, tau: float = 0.0, told_tau: float = 0.0,
                  h: float = 1.0, fb_lead: float | None = None, fb_cut: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the scalar loop (module docstring), s+ = A s + B (n, w): n the reading's noise, w
    the servo's speed error over a period (a displacement); tau and told_tau in the units of h.
    The command is the step's: the full lead on the velocity -c x_hat / h when fb_lead is None
    (the former law), else u = (1 + fb_lead - fb_cut) omega - fb_lead v (the feedback's design,
    pcvcc.controller.servo_design; no feed-forward in this loop)."""
    lam = math.exp(-h / tau) if tau > 0 else 0.0
    beta = tau / h * (1 - lam)
    lam_c = math.exp(-h / told_tau) if told_tau > 0 else 0.0
    beta_c = told_tau / h * (1 - lam_c)
    weight = (lam_c + beta_c) / 2   # the step's command for a lagging servo (params.controller_values)
    d, big_d = told_delay, delay
    # state: true x_k .. x_{k-D}, servo v, prior estimate, the estimate's history (d), model v
    n = big_d + 1 + 1 + 1 + d + 1

    def step(s: np.ndarray, noise: float, speed: float) -> np.ndarray:
        xs, v, xh = s[:big_d + 1], s[big_d + 1], s[big_d + 2]
        hist, vh = s[big_d + 3:big_d + 3 + d], s[big_d + 3 + d]
        corr = gain * (xs[big_d] + noise - (hist[d - 1] if d else xh))
        xhat, hist = xh + corr, hist + corr
        omega = -c * xhat / h
        if fb_lead is None:
            u = (omega - weight * vh) / (1 - weight)
        else:
            u = (1 + fb_lead - fb_cut) * omega - fb_lead * vh
        x_next = xs[0] + u * h + (v - u) * beta * h + speed
        v_next = u + (v - u) * lam
        xh_next = xhat + u * h + (vh - u) * beta_c * h
        vh_next = u + (vh - u) * lam_c
        return np.concatenate([[x_next], xs[:-1], [v_next, xh_next], np.r_[xhat, hist][:d], [vh_next]])

    a = np.array([step(e, 0.0, 0.0) for e in np.eye(n)]).T
    zero = np.zeros(n)
    b = np.array([step(zero, 1.0, 0.0), step(zero, 0.0, 1.0)]).T
    return a, b


def spectral_radius(c: float, gain: float, told_delay: int, delay: int, tau: float = 0.0, told_tau: float = 0.0,
                    h: float = 1.0) -> float:
    """The largest |eigenvalue| of the scalar loop (module docstring); tau and told_tau in the
    units of h."""
    a, _ = loop_matrices(c, gain, told_delay, delay, tau, told_tau, h)
    return float(max(abs(np.linalg.eigvals(a))))


def robust_gain(delay_periods: int, lag_s: float, h: float, latency_margin: int = 1, lag_margin: float = 2.0) -> float:
    """The estimator gain the rule picks for a step told `delay_periods` and a servo lag of
    `lag_s` [s] (the largest of the configured channels), at period h [s], guarding a plant up to
    `latency_margin` periods later than told and servos up to `lag_margin` times as slow (the
    defaults: one period, twice as slow). No margin, or nothing told: 1 (the readings are
    trusted, the paper's law)."""
    if delay_periods == 0 and lag_s == 0:
        return 1.0
    if latency_margin <= 0 and lag_margin <= 1.0:
        return 1.0
    worst = {gain: worst_radius(gain, delay_periods, lag_s / h, latency_margin, lag_margin) for gain in CANDIDATES}
    best = min(worst.values())
    return max(gain for gain, radius in worst.items() if radius <= best + SLACK)


def worst_radius(gain: float, delay_periods: int, tau: float, latency_margin: int = 1,
                 lag_margin: float = 2.0) -> float:
    """The largest spectral radius of the loops the rule guards against, over COVERED_C: the
    plant `latency_margin` periods later than told, and its servo `lag_margin` times as slow
    (tau in periods)."""
    loops = []
    if latency_margin > 0:
        loops.append((delay_periods + latency_margin, tau))
    if lag_margin > 1.0:
        loops.append((delay_periods, lag_margin * tau))
    return max(spectral_radius(c, gain, delay_periods, delay, tau_true, tau) for c in COVERED_C for delay, tau_true in loops)
