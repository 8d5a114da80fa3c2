"""The controller's parameter vector: every gain, b, the targets and the bounds, in one layout.

The step takes them as one input vector so that tuning needs no regeneration. The layout is
defined here once; the generated header, the FMU's variables and the Python backend all read it.
"""

from __future__ import annotations

import math

import numpy as np

from pcvcc.config.schema import Config, ControllerSettings, Task
from pcvcc.layout import Layout
from pcvcc.controller.robust_gain import robust_gain
from pcvcc.tasks.schemes import SCHEMES

__all__ = ["CONTROLLER_SETTINGS", "COUNTS", "ParamLayout", "controller_values", "entry_labels",
           "task_parameters"]

# name, size ("m" = joints of one arm, "n" = 2 + 2m controlled velocities), unit, description
_FIELDS: tuple[tuple[str, str, str, str], ...] = (
    ("zeta", "1", "1/s", "position-error feedback gain of the DNN (Eq. 27)"),
    ("sigma", "1", "1/s", "convergence coefficient of the auxiliary state s (Eq. 26)"),
    ("alpha", "1", "1", "criterion weight (Eq. 21); 0 gives the min-norm baseline"),
    ("rho", "1", "s", "time shift of g(t) = exp(t - rho) (Eq. 14)"),
    ("lambda1", "1", "1/s", "mount-point convergence gain (Eq. 14)"),
    ("lambda2", "1", "1/s", "wheel-mode convergence gain (Eq. 15)"),
    ("lambda3", "1", "1/s", "joint convergence gain (Eqs. 16, 17)"),
    ("b", "1", "1", "wheel mode: b < 0 keeps the heading, b > 0 turns on the spot (Eq. 15)"),
    ("x_p", "1", "m", "target x of the left mount point s_l (Eq. 13)"),
    ("y_p", "1", "m", "target y of the left mount point s_l (Eq. 13)"),
    ("theta_lp", "m", "rad", "target joint angles of the left arm (Eq. 16)"),
    ("theta_rp", "m", "rad", "target joint angles of the right arm (Eq. 17)"),
    ("omega_min", "n", "rad/s", "lower velocity bounds, wheels then joints (Eq. 12)"),
    ("omega_max", "n", "rad/s", "upper velocity bounds, wheels then joints (Eq. 12)"),
    ("theta_min", "2m", "rad", "lower joint position limits (URDF), left arm then right arm"),
    ("theta_max", "2m", "rad", "upper joint position limits (URDF), left arm then right arm"),
    ("kkt_floor", "1", "m2", "KK' eigenvalue below which K counts as near singular (damped solve)"),
    ("stale_periods", "1", "1", "periods without a fresh measurement before the robot stops"),
    # what the law is told (the controller settings; a plant scenario replaces this block)
    ("ctl_delay", "1", "1", "a measurement's age on arrival, predicted over [periods] (0 .. max_delay_periods)"),
    ("gain_pose", "1", "1", "estimator gain of the platform pose x_sp, y_sp, mu (1: trust the sensor fully)"),
    ("gain_wheels", "1", "1", "estimator gain of the wheel angles (1: trust the encoders fully)"),
    ("gain_joints", "1", "1", "estimator gain of the joint angles (1: trust the encoders fully)"),
    ("lag_decay", "n", "1", "exp(-h/tau) of each servo's expected first-order lag tau (0: no lag)"),
    ("lag_avg", "n", "1", "(tau/h)(1 - exp(-h/tau)): the start velocity's share in a period's average"),
    ("lag_weight", "n", "1", "the start velocity's weight in the command, u = (omega - w v)/(1 - w)"),
    # monitors
    ("track_lost_m", "1", "m", "tracking error above which tracking counts as lost ..."),
    ("track_lost_periods", "1", "1", "... for this many periods: the robot stops"),
    ("osc_step", "1", "rad/s", "a command change this large counts for the oscillation monitor"),
    ("osc_rate", "1", "1", "smoothing of the oscillation score: h / window"),
    ("osc_threshold", "1", "1", "oscillation score (reversals per period) above which the robot stops"),
)
CONTROLLER_SETTINGS = ("ctl_delay", "lag_weight")  # the first and last field of that block
# The fields that are whole numbers of periods (p carries them as doubles, the step compares them
# with counters): Integer variables of the FMU, each with its smallest allowed value.
COUNTS = {"stale_periods": 1, "ctl_delay": 0, "track_lost_periods": 1}


def entry_labels(m: int) -> dict[str, tuple[str, ...]]:
    """What each entry of each field of p is, by field name ("" for a scalar): the size keys of
    the layout spelled out (wheels, then the left arm's joints, then the right arm's), for the
    descriptions of the FMU's variables."""
    joints = tuple(f"joint {i + 1}" for i in range(m))
    both = tuple(f"{arm} arm joint {i + 1}" for arm in ("left", "right") for i in range(m))
    by_key = {"1": ("",), "m": joints, "2m": both, "n": ("left wheel", "right wheel") + both}
    return {name: by_key[size] for name, size, _, _ in _FIELDS}


class ParamLayout(Layout):
    """Where each named parameter sits in the vector p."""

    @classmethod
    def for_arms(cls, m: int) -> "ParamLayout":
        return cls(Layout.of(_FIELDS, {"1": 1, "m": m, "2m": 2 * m, "n": 2 + 2 * m}).fields)

    @property
    def controller_settings(self) -> tuple[int, int]:
        """(offset, size) of what the law is told (delay, estimator gains, lag): the block a plant
        scenario replaces (the generated plant table holds one per plant)."""
        return self.span(*CONTROLLER_SETTINGS)


# A continuous joint has no position limits (theta_min/theta_max = -+inf in the config), but the
# step treats a parameter vector that is not finite as a fault. So p carries them as
# -+UNBOUNDED_LIMIT: finite, and so far out that the step's joint-limit cut (limit - theta) / h
# never binds (the cut's ends are clamped into the velocity bounds anyway). 1e30, not more: a
# float build holds it, and its cut stays finite there (1e30 / 1e-3 s = 1e33 < FLT_MAX = 3.4e38).
UNBOUNDED_LIMIT = 1e30  # [rad]


def controller_values(config: Config, settings: ControllerSettings) -> dict[str, float | np.ndarray]:
    """The controller-settings block of p for `settings` at the config's period: the delay, the
    estimator gains ("auto": pcvcc.controller.robust_gain's rule) and the lag model's factors.

    The command of a lagging servo that starts a period at v is u = (omega - w v)/(1 - w). With
    w = exp(-h/tau) the servo ends the period at omega; with w = (tau/h)(1 - exp(-h/tau)) its
    average over the period is omega, which tracks best but rings: the servo ends far past omega
    and the next command swings back (an alternating mode at -0.93 per period for tau = 5 h, which
    measurement noise keeps ringing). The weight is their mean: the alternating mode is about -0.3
    for any tau, and most of the average's accuracy stays (ok-straight, 5 ms lag: 2.0e-6 m, against
    1.5e-6 for the average and 2.5e-6 for the end velocity).
    """
    h = config.period
    lag = np.asarray(settings.lag_s or (0.0,) * config.n_omega, dtype=float)
    auto = robust_gain(settings.delay_periods, float(lag.max(initial=0.0)), h)
    decay = np.array([math.exp(-h / tau) if tau > 0 else 0.0 for tau in lag])
    # (tau/h)(1 - exp(-h/tau)) = -(tau/h) expm1(-h/tau), accurate for tau >> h too
    avg = np.array([-(tau / h) * math.expm1(-h / tau) if tau > 0 else 0.0 for tau in lag])
    gain = lambda g: auto if g is None else g  # noqa: E731
    return dict(ctl_delay=float(settings.delay_periods), gain_pose=gain(settings.gain_pose),
                gain_wheels=gain(settings.gain_wheels), gain_joints=gain(settings.gain_joints),
                lag_decay=decay, lag_avg=avg, lag_weight=(decay + avg) / 2)


def task_parameters(config: Config, task: Task, *, scheme: str = "pcvcc",
                    settings: ControllerSettings | None = None) -> np.ndarray:
    """The parameter vector of `task`; scheme "min-norm" sets alpha = 0 (kappa = 0).

    Args:
        settings: what the law is told (default: the config's [controller]; a plant scenario's own).
    """
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r} (allowed: {', '.join(SCHEMES)})")
    g, tg, mo = task.gains, task.target, config.monitors
    h = config.period
    values = dict(
        zeta=g.zeta, sigma=g.sigma, alpha=0.0 if scheme == "min-norm" else g.alpha, rho=g.rho,
        lambda1=g.lambda1, lambda2=g.lambda2, lambda3=g.lambda3, b=g.b, x_p=tg.x_p, y_p=tg.y_p,
        theta_lp=tg.theta_lp, theta_rp=tg.theta_rp,
        omega_min=config.omega_min, omega_max=config.omega_max,
        theta_min=np.maximum(config.theta_min, -UNBOUNDED_LIMIT),
        theta_max=np.minimum(config.theta_max, UNBOUNDED_LIMIT),
        kkt_floor=config.kkt_floor, stale_periods=float(config.stale_periods),
        track_lost_m=mo.track_lost_m, track_lost_periods=float(max(1, round(mo.track_lost_s / h))),
        osc_step=mo.oscillation_step, osc_rate=min(1.0, h / mo.oscillation_window_s),
        osc_threshold=mo.oscillation_reversals * h / mo.oscillation_window_s,
        **controller_values(config, settings or config.controller))
    return ParamLayout.for_arms(config.m).pack(values)
