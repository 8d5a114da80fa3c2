"""The thresholds of the servo model's monitors, designed from what the law is told
(docs/actuators.md, "The monitors of the servo model").

* The mismatch monitor (FAULT_MISMATCH, pcvcc.controller.monitors.mismatch). Over each period the
  estimator moves a servo's angle by its lag model. A servo that lags by theta more than the model
  (a lag the law was not told, or told too short) moves theta dv less, dv the model's velocity
  change over the period; the estimate corrects a share K (the servo's gain_x) of each
  innovation, so its prior error is theta phi with phi_k = s_{k-1} + dv_k, s_k = (1 - K) phi_k
  (the estimate's sensitivity to the missing lag), and the innovation is -theta phi + noise.
  With p_k = v_k - s_k, p_k = p_{k-1} + K phi_k and phi_k = v_k - p_{k-1}: p is the model's
  velocity as the estimate has taken it in (smoothed by its gain), the step's memory mis_taken.
  Both the innovation and phi are smoothed by the same exponential average (rate h / window);
  being linear, the averages keep the relation, m = -theta M_phi. The latency the robustness rule
  guards (a reading L = latency_margin_periods periods later than told) is a lag of up to L h,
  and, varying from reading to reading, an innovation of up to L times the period's motion Delta,
  which the average shrinks by sqrt(r/(2 - r)). What the law can stand is that; the estimate's
  bias (1 - K) of the rest beyond the sensors' spread is a mismatch:

      (1 - K) (|m| - L h |M_phi| - c_j L |Delta|) > mismatch_sigmas sqrt(S)

  with c_j = mismatch_sigmas sqrt(r/(2 - r)) and sqrt(S) the filter's own innovation spread
  (pcvcc.controller.kalman; not shrunk: a quantised reading's error persists while the joint is
  slow). A reading the estimate takes fully (K = 1) carries no model's bias: never flagged.
* The innovation monitor's step allowance. A servo whose command changes by du follows it with
  its lag; a saturating servo (a full-speed step against its torque) follows it slower than the
  first-order model. The monitor allows a servo step_lag_factor times slower than told: its gap to
  the command, at most E_k = lambda E_{k-1} + max |du_k| over the servo group (the servos of a
  group carry one body: a wheel's step drags the other), lambda = exp(-h/(step_lag_factor tau))
  with tau the group's slowest told lag, moves it avg h E less than the model over a period, avg
  = (tau_s/h)(1 - lambda) that servo's average share; the pose moves with the wheels (r_w per
  rad of x_sp and y_sp, r_w/a of mu). The innovation's spread is innov_sigma + scale E (the step's
  error is a bound, not a noise: it adds to the spread). Told no lag, the model's servo follows at
  once and so does the slower one: no allowance.
"""

from __future__ import annotations

import math

import numpy as np

from pcvcc.config.schema import Config, ControllerSettings
from pcvcc.controller.kalman import EstimatorDesign

BOUND_CAP = 1e9   # [rad]: the mismatch bound of a servo read with gain 1 (never flagged), the parameters' BIG


def mismatch_rate(config: Config) -> float:
    """The mismatch monitor's smoothing rate per period, h / mismatch_window_s (at most 1)."""
    return min(1.0, config.period / config.monitors.mismatch_window_s)


def _slower_servo(tau: float, factor: float, h: float) -> tuple[float, float]:
    """(decay, average share) over one period of a servo `factor` times slower than tau (0, 0:
    no lag)."""
    if tau <= 0:
        return 0.0, 0.0
    slow = factor * tau
    # (tau_s/h)(1 - exp(-h/tau_s)) = -(tau_s/h) expm1(-h/tau_s), accurate for tau_s >> h too
    return math.exp(-h / slow), -(slow / h) * math.expm1(-h / slow)


def monitor_values(config: Config, settings: ControllerSettings, design: EstimatorDesign) -> dict[str, object]:
    """The monitors' block of p for `settings` (module docstring)."""
    h, mo, pf, m = config.period, config.monitors, config.platform, config.m
    lag = np.asarray(settings.lag_s or (0.0,) * config.n_omega, dtype=float)
    decay_w, avg_w = _slower_servo(float(lag[0:2].max()), mo.step_lag_factor, h)
    decay_j, avg_j = _slower_servo(float(lag[2:].max(initial=0.0)), mo.step_lag_factor, h)
    step_scale = h * np.r_[avg_w * np.array([pf.r_w, pf.r_w, pf.r_w / pf.a]), np.full(2, avg_w), np.full(2 * m, avg_j)]
    servos = slice(3, config.nq)
    keep = 1.0 - design.gain_x[servos]
    bound = mo.mismatch_sigmas * design.filter_sigma[servos]
    # the test is |m| - ... > bound / (1 - K); a servo read with K = 1 is never flagged
    mis_bound = np.where(keep * BOUND_CAP > bound, bound / np.where(keep > 0, keep, 1.0), BOUND_CAP)
    rate = mismatch_rate(config)
    latency = settings.latency_margin_periods
    return dict(step_decay_wheels=decay_w, step_decay_joints=decay_j, step_scale=step_scale,
                mis_bound=mis_bound, mis_guard=latency * h,
                mis_jitter=mo.mismatch_sigmas * math.sqrt(rate / (2.0 - rate)) * latency)
