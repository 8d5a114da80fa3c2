"""The estimator's gains from the sensors' datasheet: a steady-state Kalman filter per channel.

Each entry of the configuration q is one channel: x_sp, y_sp, mu (the platform's pose), the two
wheel angles and the 2m joint angles. The step's model of a channel over one period h is

    x+ = x + h (u + b) + w_x        the rate the model commands u, plus a bias b it learns
    b+ = b + w_b                    the bias drifts
    y  = x + v                      the reading

with u the servo's modelled rate (the lag model) and b the rate the servo falls short by under
load (its sag) or the platform by in slip. The noises come from what the config tells the law
(ControllerSettings, in datasheet units):

* v: the reading's error, var = res^2 / 12 + sigma^2: an encoder's quantisation (encoder_rad,
  uniform over one count) and its noise (joint_noise_rad); a localiser's noise (pose_noise), or,
  with the pose from the wheels' odometry, the wheel encoders' quantisation carried to the pose;
* w_x: what the model gets wrong within a period that is no bias, the servo's speed error:
  h speed_accuracy times the channel's velocity bound (a velocity loop's accuracy, a fraction
  of its full speed);
* w_b: how fast the bias can change: a sag of servo_droop [rad/s] at the largest load changes as
  the joint moves, at most droop times the velocity bound per second; slip deficits change with
  the platform's speed, `slip` times its top speed in a second (ACCEL_TIME).

The Riccati recursion is iterated to its steady state; its gains (K_x, K_b) are the estimator's
and sqrt(H P H' + var v) is the innovation's expected spread, which the innovation monitor
normalises by, widened by the bias the filter may not have learned yet and by a reading as late as
the robustness rule guards (latency_margin_periods periods of motion at the velocity bound). Two rules sit on top:

* the robustness rule (pcvcc.controller.robust_gain): a law told a delay or a servo lag trusts a
  reading at most as far as a plant one period slower than told, or with servos twice as slow,
  stays stable; per group (the pose moves with the wheels' servos, the joints with theirs), K_x is
  the smaller of the two;
* `gain_pose`, `gain_wheels`, `gain_joints` of the config override K_x per group (an override
  only: the shipped configs set none).

Exact sensors (no noise, no quantisation) give K_x = 1: the estimate is the reading, the paper's
law unchanged. Nothing told about sag or slip gives K_b = 0: no bias is learned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pcvcc.config.schema import Config, ControllerSettings
from pcvcc.controller.robust_gain import robust_gain

ACCEL_TIME = 1.0        # [s]: a slip deficit may change from nothing to its largest in this long
SETTLE_MAX_S = 0.05     # [s]: the longest the robot waits for its estimate to settle before it moves
RICCATI_TOL = 1e-15      # the Riccati iteration stops when P changes less than this, relatively
_MAX_ITER = 200000
SIGMA_FLOOR = 1e-12   # [m or rad]: the innovation spread of an exact model and sensor (rounding)


@dataclass(frozen=True)
class EstimatorDesign:
    """The estimator's block of p (one entry per entry of q) and how it came about.

    Attributes:
        gain_x: the position gains (Kalman, capped by the robustness rule, or overridden).
        gain_b: the bias gains [1/s]: the bias moves by gain_b times the innovation.
        bias_max: the largest bias each entry may learn [rad/s or m/s].
        innov_sigma: the innovation's expected spread [m or rad].
        settle_readings: readings averaged before the robot first moves.
        noise: the reading's standard deviation per channel [m or rad] (the feedback's design reads it: pcvcc.controller.servo_design).
        speed_noise: the servo's speed error over one period per channel, h speed_accuracy x the
            channel's top rate [m or rad] (the feedback's design, pcvcc.controller.servo_design).
    """

    gain_x: np.ndarray
    gain_b: np.ndarray
    bias_max: np.ndarray
    innov_sigma: np.ndarray
    settle_readings: int
    noise: np.ndarray
    speed_noise: np.ndarray


def steady_state(h: float, q_x: float, q_b: float, r: float) -> tuple[float, float, float]:
    """(K_x, K_b, S): the steady-state Kalman gains of the channel model (module docstring) for
    process variances q_x, q_b and reading variance r, and the innovation variance S.

    With no bias drift (q_b = 0) the bias' variance only decays as 1/k (the recursion would take
    10^5 steps), its gain to 0: the position is then a random walk read with noise, solved in
    closed form. Otherwise the recursion is iterated to its steady state, which it reaches
    geometrically (the generated parameters must come out the same on every machine: no LAPACK)."""
    if r > 0 and q_b == 0:
        # the prior variance P of x+ = x + w, y = x + v: P^2 - q_x P - q_x r = 0
        prior = (q_x + math.sqrt(q_x * q_x + 4 * q_x * r)) / 2
        S = prior + r
        return float(min(1.0, prior / S)), 0.0, float(S)
    F = np.array([[1.0, h], [0.0, 1.0]])
    Q = np.diag([q_x, q_b])
    P = np.diag([q_x + r + 1e-300, q_b])
    for _ in range(_MAX_ITER):
        prior = F @ P @ F.T + Q
        S = prior[0, 0] + r
        K = prior[:, 0] / S if S > 0 else np.array([1.0, 0.0])
        post = prior - np.outer(K, prior[0, :])
        post = (post + post.T) / 2
        if np.all(np.abs(post - P) <= RICCATI_TOL * np.maximum(np.abs(P), 1e-300)):
            P = post
            break
        P = post
    prior = F @ P @ F.T + Q
    S = prior[0, 0] + r
    if S <= 0:
        return 1.0, 0.0, 0.0
    K = prior[:, 0] / S
    return float(min(1.0, K[0])), float(max(0.0, K[1])), float(S)


def _channel_specs(config: Config, s: ControllerSettings) -> tuple[np.ndarray, ...]:
    """Per entry of q: the reading's variance, the speed error's and the bias drift's standard
    deviations [per s], and the largest bias."""
    pf, m = config.platform, config.m
    bound = np.maximum(np.abs(np.asarray(config.omega_min)), np.abs(np.asarray(config.omega_max)))
    wheel = float(bound[0:2].max())
    v_max = pf.r_w * wheel                      # the platform's top speed [m/s]
    turn_max = pf.r_w / pf.a * wheel            # and turn rate [rad/s]
    q_res = np.r_[np.zeros(3), np.full(2 + 2 * m, s.encoder_rad)]
    q_noise = np.r_[np.asarray(s.pose_noise, dtype=float), np.zeros(2), np.full(2 * m, s.joint_noise_rad)]
    var = q_res ** 2 / 12 + q_noise ** 2
    if s.base_pose == "odometry":
        # the pose is the wheels' readings integrated: one wheel count moves it r_w res (turns it r_w/(2a) res)
        wheel_var = s.encoder_rad ** 2 / 12
        var[0:3] = wheel_var * np.array([pf.r_w ** 2 / 2, pf.r_w ** 2 / 2, (pf.r_w / (2 * pf.a)) ** 2 * 2])
    rate = np.r_[v_max, v_max, turn_max, bound]                 # each entry's top rate [per s]
    speed_err = s.speed_accuracy * rate
    droop = np.r_[np.zeros(3), np.asarray(s.servo_droop or (0.0,) * config.n_omega, dtype=float)]
    slip = np.r_[np.full(3, s.slip), np.zeros(2 + 2 * m)]
    # a sag changes as the joint moves: at most droop x the velocity bound per second; a slip
    # deficit with the platform's speed, from nothing to its largest in ACCEL_TIME
    drift = droop * rate + slip * rate / ACCEL_TIME             # [per s^2]
    bias_max = 2 * droop + slip * rate
    return var, speed_err, drift, bias_max, rate


def estimator_design(config: Config, settings: ControllerSettings) -> EstimatorDesign:
    """The estimator's gains for what `settings` tells the law (module docstring)."""
    h = config.period
    var, speed_err, drift, bias_max, rate = _channel_specs(config, settings)
    kx, kb, sig = [], [], []
    for i in range(config.nq):
        a, b, S = steady_state(h, (h * speed_err[i]) ** 2, (h * drift[i]) ** 2, var[i])
        kx.append(a)
        kb.append(b)
        # the spread the monitor expects: the filter's, the bias it may not have learned yet, and a
        # reading as much later than told as the robustness rule guards (a period's motion each)
        late = settings.latency_margin_periods * h * rate[i]
        sig.append(math.sqrt(S + (h * bias_max[i]) ** 2 + late ** 2))
    gain_x = np.array(kx)
    groups = {"gain_pose": slice(0, 3), "gain_wheels": slice(3, 5), "gain_joints": slice(5, config.nq)}
    lag = np.asarray(settings.lag_s or (0.0,) * config.n_omega, dtype=float)
    # each group's servos: the pose moves with the wheels
    group_lag = {"gain_pose": lag[0:2].max(), "gain_wheels": lag[0:2].max(), "gain_joints": lag[2:].max(initial=0.0)}
    for key, where in groups.items():
        cap = robust_gain(settings.delay_periods, float(group_lag[key]), h, settings.latency_margin_periods,
                          settings.lag_margin)
        gain_x[where] = np.minimum(gain_x[where], cap)
        override = getattr(settings, key)
        if override is not None:
            gain_x[where] = override
    # the robot moves once the running mean has taken in 1/K readings, or after SETTLE_MAX_S
    settle = int(min(math.ceil(1.0 / float(gain_x.min()) - 1e-9), max(1, round(SETTLE_MAX_S / h))))
    return EstimatorDesign(gain_x=gain_x, gain_b=np.array(kb), bias_max=bias_max,
                           innov_sigma=np.maximum(np.array(sig), SIGMA_FLOOR), settle_readings=max(1, settle), noise=np.sqrt(var),
                          speed_noise=h * speed_err)
