"""The controller's parameter vector: every gain, b, the targets, the bounds, what the law is told
about its sensors and servos, and the monitors' thresholds, in one layout, each field with the
range it must lie in.

The step takes them as one input vector so that tuning needs no regeneration, and it assumes them
valid: they are checked when they are set (pcvcc.controller.param_check, generated as
<name>_check_params), not every period. The layout and the ranges are defined here once; the
generated header, the FMU's variables (min/max), the check and the Python backend all read them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pcvcc.config.schema import Config, ControllerSettings, Task
from pcvcc.controller.faults import INPUT_LIMIT
from pcvcc.controller.kalman import EstimatorDesign, estimator_design
from pcvcc.controller.monitor_design import mismatch_rate, monitor_values
from pcvcc.controller.servo_design import SETTLE_S, ServoRefused, design_group, first_move_lead, radius_limit
from pcvcc.layout import Layout
from pcvcc.tasks.schemes import SCHEMES

__all__ = ["CONTROLLER_SETTINGS", "COUNTS", "NO_ACCEL_LIMIT", "ParamLayout", "Range", "UNBOUNDED_LIMIT", "controller_values",
           "entry_labels", "task_parameters"]

# A continuous joint has no position limits (theta_min/theta_max = -+inf in the config), but the
# parameters must be finite and bounded. So p carries them as -+UNBOUNDED_LIMIT: so far out that
# the step's joint-limit cut (limit - theta) / h never binds (the cut's ends are clamped into the
# velocity bounds anyway). 1e30, not more: a float build holds it, and its cut stays finite there
# (1e30 / 1e-3 s = 1e33 < FLT_MAX = 3.4e38).
UNBOUNDED_LIMIT = 1e30  # [rad]
# The largest gain, bound or target the check lets through: with the inputs bounded by INPUT_LIMIT
# (pcvcc.controller.faults), no product in the step can overflow, in float either.
BIG = 1e9
# A servo with no acceleration limit is told this one [rad/s^2] (p has no "none": as with
# UNBOUNDED_LIMIT, a value in range so far out that it never binds): its command may then stand
# BIG lag_span >= BIG h from its velocity, 1e6 rad/s at 1 kHz, past any servo's velocity bound, and
# the limit's clamp returns the command unchanged, to the bit.
NO_ACCEL_LIMIT = BIG


@dataclass(frozen=True)
class Range:
    """The values a parameter's entries may take: lo <= x <= hi (strict where `open_lo`/`open_hi`),
    whole numbers where `count`. Every field's range is finite."""

    lo: float
    hi: float
    open_lo: bool = False
    open_hi: bool = False
    count: bool = False

    def words(self) -> str:
        """The range as a message says it: "[0, 1e+09]", "(0, 1]", "0 .. 2 (a whole number)"."""
        if self.count:
            return f"{self.lo:g} .. {self.hi:g} (a whole number)"
        return f"{'(' if self.open_lo else '['}{self.lo:g}, {self.hi:g}{')' if self.open_hi else ']'}"


GAIN = Range(0.0, BIG)
FREE = Range(-BIG, BIG)
POSITIVE = Range(0.0, BIG, open_lo=True)
FRACTION = Range(0.0, 1.0, open_lo=True)           # (0, 1]
BELOW_ONE = Range(0.0, 1.0, open_hi=True)          # [0, 1): a lag factor (the command divides by 1 - w)
MAX_DELAY = -1.0  # placeholder: ctl_delay's upper end is the config's max_delay_periods

# name, size ("m" = joints of one arm, "n" = 2 + 2m controlled velocities, "nq" = 5 + 2m
# configuration entries), unit, description, range
_FIELDS: tuple[tuple[str, str, str, str, Range], ...] = (
    ("zeta", "1", "1/s", "position-error feedback gain of the DNN (Eq. 27)", GAIN),
    ("sigma", "1", "1/s", "convergence coefficient of the auxiliary state s (Eq. 26)", GAIN),
    ("alpha", "1", "1", "criterion weight (Eq. 21); 0 gives the min-norm baseline", GAIN),
    ("rho", "1", "s", "time shift of g(t) = exp(t - rho) (Eq. 14)", FREE),
    ("lambda1", "1", "1/s", "mount-point convergence gain (Eq. 14)", GAIN),
    ("lambda2", "1", "1/s", "wheel-mode convergence gain (Eq. 15)", GAIN),
    ("lambda3", "1", "1/s", "joint convergence gain (Eqs. 16, 17)", GAIN),
    ("b", "1", "1", "wheel mode: b < 0 keeps the heading, b > 0 turns on the spot (Eq. 15); not 0", FREE),
    ("x_p", "1", "m", "target x of the left mount point s_l (Eq. 13)", FREE),
    ("y_p", "1", "m", "target y of the left mount point s_l (Eq. 13)", FREE),
    ("theta_lp", "m", "rad", "target joint angles of the left arm (Eq. 16)", FREE),
    ("theta_rp", "m", "rad", "target joint angles of the right arm (Eq. 17)", FREE),
    ("omega_min", "n", "rad/s", "lower velocity bounds, wheels then joints (Eq. 12)", Range(-BIG, 0.0)),
    ("omega_max", "n", "rad/s", "upper velocity bounds, wheels then joints (Eq. 12)", Range(0.0, BIG)),
    ("theta_min", "2m", "rad", "lower joint position limits (URDF), left arm then right arm; <= theta_max",
     Range(-UNBOUNDED_LIMIT, UNBOUNDED_LIMIT)),
    ("theta_max", "2m", "rad", "upper joint position limits (URDF), left arm then right arm",
     Range(-UNBOUNDED_LIMIT, UNBOUNDED_LIMIT)),
    ("kkt_floor", "1", "m2", "a pivot of KK''s LDL' below this counts as near singular, and is raised to it (damped)",
     POSITIVE),
    ("stale_periods", "1", "1", "periods without a fresh reading before the robot stops", Range(1, BIG, count=True)),
    ("cycle_s", "1", "s", "the task's cycle: g(t) restarts every cycle_s seconds (0: one cycle, the paper's g)",
     Range(0.0, BIG)),
    # what the law is told (the controller settings; a plant scenario replaces this block)
    ("ctl_delay", "1", "1", "a reading's age on arrival when the step is not told it [periods]",
     Range(0, MAX_DELAY, count=True)),
    ("gain_x", "nq", "1", "estimator gain of each entry of q: the steady-state Kalman gain (1: trust the reading fully)",
     FRACTION),
    ("gain_b", "nq", "1/s", "estimator gain of each entry's rate bias (a servo's sag, the platform's slip): its Kalman "
     "gain", Range(0.0, 1e6)),
    ("bias_max", "nq", "", "the largest rate bias the estimator takes [m/s, rad/s]: a stalled servo cannot wind it up",
     Range(0.0, BIG)),
    ("innov_sigma", "nq", "", "the expected spread of each entry's innovation (reading less prediction) [m, rad]",
     POSITIVE),
    ("settle_readings", "1", "1", "readings averaged before the robot first moves", Range(1, BIG, count=True)),
    ("lag_decay", "n", "1", "exp(-h/tau) of each servo's expected first-order lag tau (0: no lag)", BELOW_ONE),
    ("lag_avg", "n", "1", "(tau/h)(1 - exp(-h/tau)): the start velocity's share in a period's average", BELOW_ONE),
    ("lag_lead", "n", "1", "the feed-forward's lead on a lagging servo, u_ff = omega_ff + lead (omega_ff - v_ff)",
     Range(0.0, BIG)),
    ("fb_lead", "n", "1", "the feedback's lead on a lagging servo (designed from the lag, delay and noise: "
     "pcvcc.controller.servo_design)", Range(0.0, BIG)),
    ("fb_cut", "n", "1", "the share of the feedback the command leaves out (designed with fb_lead; 0: all of it)",
     BELOW_ONE),
    ("first_lead", "n", "1", "what the feedback's lead adds to fb_lead while the recovery ramp is on (the first move "
     "after the settling readings, a restart after a stop: pcvcc.controller.servo_design.first_move_lead)",
     Range(0.0, BIG)),
    ("lag_span", "n", "s", "max(tau, h): how long a servo's command may pull at it at its acceleration limit "
     "(pcvcc.controller.command)", POSITIVE),
    ("accel_limit", "n", "rad/s2", "each servo's acceleration limit: the command keeps |u + b - v| within "
     "accel_limit lag_span (1e9 = NO_ACCEL_LIMIT: none)", POSITIVE),
    ("ramp_gain", "n", "s/rad", "1/(2 accel_limit h) for a servo faster than a period told a limit, 0 otherwise: the "
     "command's lead over its ramp, x = y + ramp_gain x_ff|x_ff| (pcvcc.controller.command)", Range(0.0, BIG)),
    ("ff_holdback", "n", "1", "1 where the feed-forward's lag model takes what the acceleration limit held back, 0 for "
     "a servo led over its ramp (ramp_gain > 0: its lead is the path's change alone; pcvcc.controller.command)",
     Range(0.0, 1.0)),
    # the servo model's monitors (pcvcc.controller.monitor_design)
    ("step_decay_wheels", "1", "1", "exp(-h/(step_lag_factor tau)) of the wheels' slowest told lag: how fast the "
     "innovation monitor's step allowance decays", BELOW_ONE),
    ("step_decay_joints", "1", "1", "... of the joints'", BELOW_ONE),
    ("step_scale", "nq", "", "each entry's innovation allowance per rad/s of a commanded change a slower servo may still "
     "be making: its displacement over a period [m or rad per rad/s]", Range(0.0, BIG)),
    ("mis_bound", "n", "rad", "the mismatch monitor's bound on each servo's smoothed innovation beyond the guard: "
     "mismatch_sigmas filter spreads over 1 - gain_x", POSITIVE),
    ("mis_guard", "1", "s", "the lag the mismatch monitor lets pass: latency_margin_periods periods", Range(0.0, BIG)),
    ("mis_jitter", "1", "1", "... and its allowance for a latency that varies within that guard, per unit of a period's "
     "motion", Range(0.0, BIG)),
    # monitors
    ("track_lost_m", "1", "m", "tracking error above which tracking counts as lost ...", POSITIVE),
    ("track_lost_periods", "1", "1", "... for this many periods: the robot stops", Range(1, BIG, count=True)),
    ("osc_step", "1", "rad/s", "a command change this large counts for the oscillation monitor", POSITIVE),
    ("osc_rate", "1", "1", "smoothing of the oscillation score: h / window", FRACTION),
    ("osc_threshold", "1", "1", "oscillation score (reversals per period) above which the robot stops", POSITIVE),
    ("innov_rate", "1", "1", "smoothing of the innovation score: h / window", FRACTION),
    ("innov_threshold", "1", "1", "innovation score (squared innovation over its spread) above which the robot stops",
     POSITIVE),
    ("mis_rate", "1", "1", "smoothing of the mismatch monitor's innovations and regressors: h / window", FRACTION),
    ("ramp_step", "1", "rad/s", "after a stop, the velocity each servo should reach changes by at most this per period "
     "(its lead may step the command by more) ...", POSITIVE),
    ("ramp_periods", "1", "1", "... for this many periods", Range(1, BIG, count=True)),
)
CONTROLLER_SETTINGS = ("ctl_delay", "mis_jitter")  # the first and last field of that block
# The fields that are whole numbers of periods (p carries them as doubles, the step compares them
# with counters): Integer variables of the FMU, each with its smallest allowed value.
COUNTS = {name: int(rng.lo) for name, _, _, _, rng in _FIELDS if rng.count}


def entry_labels(m: int) -> dict[str, tuple[str, ...]]:
    """What each entry of each field of p is, by field name ("" for a scalar): the size keys of
    the layout spelled out (wheels, then the left arm's joints, then the right arm's), for the
    descriptions of the FMU's variables."""
    joints = tuple(f"joint {i + 1}" for i in range(m))
    both = tuple(f"{arm} arm joint {i + 1}" for arm in ("left", "right") for i in range(m))
    wheels = ("left wheel", "right wheel")
    by_key = {"1": ("",), "m": joints, "2m": both, "n": wheels + both, "nq": ("x_sp", "y_sp", "mu") + wheels + both}
    return {name: by_key[size] for name, size, _, _, _ in _FIELDS}


class ParamLayout(Layout):
    """Where each named parameter sits in the vector p."""

    @classmethod
    def for_arms(cls, m: int) -> "ParamLayout":
        return cls(Layout.of([f[:4] for f in _FIELDS], {"1": 1, "m": m, "2m": 2 * m, "n": 2 + 2 * m,
                                                        "nq": 5 + 2 * m}).fields)

    @property
    def controller_settings(self) -> tuple[int, int]:
        """(offset, size) of what the law is told (delay, estimator, lag): the block a plant
        scenario replaces (the generated plant table holds one per plant)."""
        return self.span(*CONTROLLER_SETTINGS)


def param_ranges(max_delay: int) -> dict[str, Range]:
    """Each field's range, ctl_delay's upper end the generated history's length."""
    out = {}
    for name, _, _, _, rng in _FIELDS:
        out[name] = Range(rng.lo, float(max_delay), count=True) if rng.hi == MAX_DELAY else rng
    return out


def _lag_factors(lag: np.ndarray, h: float) -> dict[str, np.ndarray]:
    """The lag model's factors at period h (docs/sensors.md, "Commands for lagging servos").

    The command of a lagging servo that starts a period at v is u = (omega - w v)/(1 - w),
    = omega + lead (omega - v) with lead = w/(1 - w). With
    w = exp(-h/tau) the servo ends the period at omega; with w = (tau/h)(1 - exp(-h/tau)) its
    average over the period is omega, which tracks best but rings: the servo ends far past omega
    and the next command swings back (an alternating mode at -0.93 per period for tau = 5 h, which
    measurement noise keeps ringing). The weight is their mean: the alternating mode is about -0.3
    for any tau, and most of the average's accuracy stays (ok-straight, 5 ms lag: 2.0e-6 m, against
    1.5e-6 for the average and 2.5e-6 for the end velocity).
    """
    decay = np.array([math.exp(-h / tau) if tau > 0 else 0.0 for tau in lag])
    # (tau/h)(1 - exp(-h/tau)) = -(tau/h) expm1(-h/tau), accurate for tau >> h too
    avg = np.array([-(tau / h) * math.expm1(-h / tau) if tau > 0 else 0.0 for tau in lag])
    weight = (decay + avg) / 2
    return dict(lag_decay=decay, lag_avg=avg, lag_lead=weight / (1 - weight), lag_span=np.maximum(lag, h))


# the servo groups of the feedback's design: each group's servos (indices into omega) and the
# entries of q its feedback acts on (the pose moves with the wheels)
def _servo_groups(config: Config) -> dict[str, tuple[slice, slice]]:
    """name: (its servos in omega, the entries of q they move)."""
    return {"wheels": (slice(0, 2), slice(0, 5)), "joints": (slice(2, config.n_omega), slice(5, config.nq))}


def feedback_design(config: Config, settings: ControllerSettings, design: EstimatorDesign,
                    factors: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """fb_lead and fb_cut per servo (pcvcc.controller.servo_design), each group designed for its
    slowest servo and its smallest estimator gain, and the robot's noisiest reading.

    Raises:
        ServoRefused: a group no candidate stabilises, naming it and its figures.
    """
    h, n = config.period, config.n_omega
    lag = np.asarray(settings.lag_s or (0.0,) * n, dtype=float)
    fb_lead, fb_cut = np.zeros(n), np.zeros(n)
    # the estimate's steady-state noise, reading noise sqrt(g / (2 - g)) (a scalar Kalman filter of
    # gain g on a still state), of the robot's noisiest: what a feedback's lead multiplies
    sigma_x = float(np.max(design.noise * np.sqrt(design.gain_x / (2 - design.gain_x)), initial=0.0))
    # the estimate's per-period correction in the first move: the running mean's gain at the
    # settling readings' end (pcvcc.controller.estimator), of the robot's noisiest reading
    sigma_first = float(np.max(design.noise * np.maximum(design.gain_x, 1.0 / design.settle_readings), initial=0.0))
    first_lead = np.zeros(n)
    for name, (servos, entries) in _servo_groups(config).items():
        if servos.start >= servos.stop or not lag[servos].max(initial=0.0) > 0:
            continue
        k = servos.start + int(np.argmax(lag[servos]))
        tau = float(lag[k]) / h
        # the share from the group's own noisiest reading; but every servo's feedback carries every
        # reading's noise (the task error r_p - r(q) mixes the pose's and every joint's, and K^+
        # spreads it over all servos): no lead on any feedback when any reading is noisy
        noisy = entries.start + int(np.argmax(design.noise[entries] / np.maximum(design.speed_noise[entries], 1e-300)))
        r, q = float(design.noise[noisy] ** 2), float(design.speed_noise[noisy] ** 2)
        gain = float(design.gain_x[entries].min())
        got = design_group(float(factors["lag_lead"][k]), tau, gain, settings.delay_periods, r, q,
                           noisy=bool(np.any(design.noise > 0)), h=h,
                           latency_margin=settings.latency_margin_periods, lag_margin=settings.lag_margin,
                           sigma_x=sigma_x)
        if got is None:
            raise ServoRefused(
                f"the {name}' servos cannot be stabilised: lag {lag[k] * 1e3:g} ms, delay {settings.delay_periods} "
                f"periods, reading noise {design.noise[noisy]:.3g} (estimator gain {gain:.3g}): every feedback of the "
                f"design leaves a guarded loop (a reading {settings.latency_margin_periods} period(s) later, servos "
                f"{settings.lag_margin:g} times as slow or fast) with a spectral radius above "
                f"{radius_limit(gain, h):.6g} (it would not settle within {SETTLE_S:g} s)", value=name)
        fb_lead[servos], fb_cut[servos] = got.fb_lead, got.fb_cut
        if name == "joints":
            first_lead[servos] = first_move_lead(float(factors["lag_lead"][k]), got.fb_lead, sigma_first, h) - got.fb_lead
        # (the wheels keep fb_lead: measured, their full lead in the first move too tracks worse,
        # docs/actuators.md)
    return dict(fb_lead=fb_lead, fb_cut=fb_cut, first_lead=first_lead)


def _accel_values(accel: tuple[float, ...], lag: np.ndarray, h: float) -> dict[str, list[float]]:
    """Each servo's acceleration limit as p carries it (NO_ACCEL_LIMIT where none is told), and its
    ramp's gain: a servo faster than a period (tau < h) at its limit a reaches a new command only
    after |x|/a, x = u + b - v, and falls short of the period's displacement by x|x|/(2a); the
    command makes up for it with x = y + x_ff|x_ff|/(2 a h) (y: the velocity change the law wants
    over the period, x_ff the feed-forward's, pcvcc.controller.command). 0 where no limit is told
    or the servo lags: its command is then the one without the gain, to the bit; ff_holdback is 1
    there (the feed-forward's lag model takes what the limit held back) and 0 where the gain is on."""
    told = [a > 0 and tau < h for a, tau in zip(accel, lag)]
    return dict(accel_limit=[a if a > 0 else NO_ACCEL_LIMIT for a in accel],
                ramp_gain=[1.0 / (2.0 * a * h) if on else 0.0 for a, on in zip(accel, told)],
                ff_holdback=[0.0 if on else 1.0 for on in told])


def controller_values(config: Config, settings: ControllerSettings) -> dict[str, float | np.ndarray]:
    """The controller-settings block of p for `settings` at the config's period: the delay, the
    estimator's gains designed from the sensors' specs (pcvcc.controller.kalman), the lag
    model's factors, the feedback's design and the servos' acceleration limits."""
    h = config.period
    lag = np.asarray(settings.lag_s or (0.0,) * config.n_omega, dtype=float)
    design = estimator_design(config, settings)
    factors = _lag_factors(lag, h)
    return dict(ctl_delay=float(settings.delay_periods), gain_x=design.gain_x, gain_b=design.gain_b,
                bias_max=design.bias_max, innov_sigma=design.innov_sigma,
                settle_readings=float(design.settle_readings), **factors,
                **_accel_values(settings.accel_limit or (0.0,) * config.n_omega, lag, h),
                **feedback_design(config, settings, design, factors), **monitor_values(config, settings, design))


def task_parameters(config: Config, task: Task, *, scheme: str = "pcvcc",
                    settings: ControllerSettings | None = None) -> np.ndarray:
    """The parameter vector of `task`; scheme "min-norm" sets alpha = 0 (kappa = 0).

    Args:
        settings: what the law is told (default: the config's [controller]; a plant scenario's own).
    """
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r} (allowed: {', '.join(SCHEMES)})")
    if not task.initial.solved:   # its joint targets may follow the start
        raise ValueError(f"task {task.name!r}'s start is not solved: take it from pcvcc.config.starts.solved_task")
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
        cycle_s=task.path.period if task.path.period > 0 else 0.0,
        track_lost_m=mo.track_lost_m, track_lost_periods=float(max(1, round(mo.track_lost_s / h))),
        osc_step=mo.oscillation_step, osc_rate=min(1.0, h / mo.oscillation_window_s),
        osc_threshold=mo.oscillation_reversals * h / mo.oscillation_window_s,
        innov_rate=min(1.0, h / mo.innovation_window_s), innov_threshold=mo.innovation_sigmas ** 2,
        mis_rate=mismatch_rate(config),
        ramp_step=mo.recovery_step,
        ramp_periods=float(math.ceil(max(hi - lo for lo, hi in zip(config.omega_min, config.omega_max))
                                     / mo.recovery_step) + 1),
        **controller_values(config, settings or config.controller))
    return ParamLayout.for_arms(config.m).pack(values)


assert INPUT_LIMIT * BIG < 3.4e38  # no product of an input and a parameter overflows a float
