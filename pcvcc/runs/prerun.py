"""The kinematic pre-run: can the robot follow a task's path? `pcvcc run` asks before it starts.

A path the robot cannot follow (a point out of reach, a pose where K loses rank, a joint driven
into its limit) does not make a run fail by itself: the controller holds omega on its bounds
for thousands of periods and leaves centimetres of error. So before a run the task is run on the
exact kinematic plant (the ideal plant) at config.prerun_rate_hz, by the task's own controller
step: its scheme (pcvcc's null-space criterion or min-norm), its gains and its cuts at the
velocity bounds and the joint limits, the step generated for the pre-run's period. A minimum-norm
follower would not see what the task's criterion does: on a TIAGo arm it drives a joint into its
limit where min-norm tracks to 4e-7 m. Along the way the pre-run measures the tracking error (on
the true state), the smallest eigenvalue of KK' and each joint's distance to its limits. The
path is refused, with the reason, when the error exceeds config.prerun_max_err, when KK' drops
below faults.kkt_floor (the step would flag K as near singular), when a joint reaches a limit, or
when the step stops the robot (its tracking or oscillation monitor, say). A task without a path
(the adjust solver) is refused when a joint target lies outside the joint's limits. A path that
repeats (path.period > 0) is checked over one period.

With an acceleration limit told (`accel_limit`, the run's plant's controller settings) the path
is also refused when it needs more: the pre-run's law is then told no limit, so that its commands
are what the path asks of the servos, and each servo's need is its command's change per pre-run
period over that period, |u_k - u_(k-1)| / h from rest (u_(-1) = 0: a path that starts at a
velocity needs a jump). That is the law's whole command, the criterion's null-space motion
included (on ok-spin it needs 2.98 rad/s^2 where the path's feed-forward K's alone asks 1.78),
as a 10 ms average: 1.752 rad/s^2 on ok-straight against 1.754 measured at 1 kHz.

The pre-run samples ten times more coarsely than a 1 kHz run, so its error is larger than the
run's (about 1e-5 m where the run tracks to 1e-6 m) and its verdict is about the path and the
law's use of the null space, not a forecast of the run's figures; a run that ends off the path
says so with its own exit code (pcvcc.cli, EXIT_OFF_PATH).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task
from pcvcc.config.schema import IDEAL, Config, Task
from pcvcc.config.starts import solved_task
from pcvcc.controller.faults import FAULT_BITS, FAULT_WORDS, STOPPING_FAULTS
from pcvcc.controller.params import NO_ACCEL_LIMIT, ParamLayout
from pcvcc.errors import PcvccError
from pcvcc.model.urdf import inspect_arm
from pcvcc.tasks.paths import segment_text
from pcvcc.tasks.robots import robot_for

_LIMIT_TOUCH = 1e-9   # a joint this close to a limit has reached it [rad]


class PathRefused(PcvccError):
    """The pre-run found that the robot cannot follow a task's path."""


@dataclass(frozen=True)
class PreRun:
    """What the pre-run of one task found.

    Attributes:
        task: the task's name.
        reasons: why the path is refused (empty: it is not).
        max_err: largest |r_p - r| along the pre-run [m] and its time t_max_err [s].
        min_eig: smallest eigenvalue of KK' [m^2] and its time t_min_eig [s].
        min_margin: smallest distance of a joint to its limits [rad] (inf: none has limits),
            the joint and the time.
        checked: seconds of the path followed; steps: periods of 1 / prerun_rate_hz.
        max_accel: the largest acceleration a servo's command needs [rad/s^2] (module
            docstring), the servo (accel_servo) and the time (t_max_accel).
    """

    task: str
    reasons: tuple[str, ...]
    max_err: float = 0.0
    t_max_err: float = 0.0
    min_eig: float = float("inf")
    t_min_eig: float = 0.0
    min_margin: float = float("inf")
    margin_joint: str = ""
    t_min_margin: float = 0.0
    checked: float = 0.0
    steps: int = 0
    max_accel: float = 0.0
    accel_servo: str = ""
    t_max_accel: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.reasons

    def text(self) -> str:
        """One line: the verdict and the figures."""
        head = f"{self.task}: " + ("ok" if self.ok else "REFUSED: " + "; ".join(self.reasons))
        if not self.steps:
            return head
        margin = "no joint limits" if not np.isfinite(self.min_margin) else \
            f"nearest joint limit {self.min_margin if self.min_margin > _LIMIT_TOUCH else 0:.3g} rad " \
            f"({self.margin_joint}, t = {self.t_min_margin:.2f} s)"
        return (f"{head} (pre-run of {self.checked:g} s: max |r_p - r| {self.max_err:.2e} m at t = "
                f"{self.t_max_err:.2f} s, min eig KK' {self.min_eig:.3g} m^2 at t = {self.t_min_eig:.2f} s, {margin})")

    def to_json(self) -> dict:
        """Plain JSON (null for a figure there is none of: no path, no joint limits)."""
        finite = lambda v: v if np.isfinite(v) else None  # noqa: E731
        return dict(ok=self.ok, reasons=list(self.reasons), max_err=self.max_err, t_max_err=self.t_max_err,
                    min_eig=finite(self.min_eig), t_min_eig=self.t_min_eig, min_margin=finite(self.min_margin),
                    margin_joint=self.margin_joint, t_min_margin=self.t_min_margin, checked_s=self.checked,
                    steps=self.steps, max_accel=self.max_accel, accel_servo=self.accel_servo,
                    t_max_accel=self.t_max_accel)


def prerun(config: Config, task: Task | str, scheme: str = "pcvcc",
           accel_limit: tuple[float, ...] | None = None) -> PreRun:
    """Run `task` by its own step on the exact plant (see the module docstring) and say whether
    its path can be followed.

    Args:
        config: the robot.
        task: the task or its name (a task of `config`).
        scheme: the run's scheme ("pcvcc" or "min-norm").
        accel_limit: the servos' acceleration limits the run's law is told [rad/s^2] (() or 0:
            none; default: the config's [controller]).
    """
    told = config.controller.accel_limit if accel_limit is None else accel_limit
    task = solved_task(config, task)
    names = [f"{side} '{n}'" for side, arm in (("left", config.left), ("right", config.right))
             for n in inspect_arm(arm).joint_names]
    lo, hi = np.array(config.theta_min), np.array(config.theta_max)
    if task.path.kind == "none":
        target = np.concatenate([task.target.theta_lp, task.target.theta_rp])
        out = [f"target {n} = {v:g} rad is outside its range [{a:g}, {b:g}]"
               for n, v, a, b in zip(names, target, lo, hi) if not a <= v <= b]
        return PreRun(task=task.name, reasons=tuple(out))

    setup = _unlimited(setup_task(config, task.name, scheme=scheme, rate_hz=config.prerun_rate_hz, plant=IDEAL))
    h = setup.h
    checked = min(task.duration, task.path.period) if task.path.period > 0 else task.duration
    steps = max(1, int(round(checked / h)))
    log = run_python(setup, steps=min(steps, setup.steps))
    model = robot_for(config)
    m2 = 2 * config.m
    t = log.col("t")
    q = log.data[:, 1:1 + 5 + m2]
    err = log.col("track_err")            # |r_p - r| of the true state
    theta = q[:, 5:]
    margins = np.minimum(theta - lo, hi - theta)
    eigs = np.array([_min_eig(np.asarray(model.kinematics(qk)[1])) for qk in q])
    k_err, k_eig = int(np.argmax(err)), int(np.argmin(eigs))
    k_margin, j_margin = np.unravel_index(int(np.argmin(margins)), margins.shape) if m2 else (0, 0)
    acc = _accelerations(log, h)   # each servo's need, for the figure and for the refusal
    st = dict(max_err=float(err[k_err]), t_max_err=float(t[k_err]), min_eig=float(eigs[k_eig]),
              t_min_eig=float(t[k_eig]), min_margin=float(margins[k_margin, j_margin]) if m2 else np.inf,
              margin_joint=names[j_margin] if m2 else "", t_min_margin=float(t[k_margin]),
              **_accel_need(log, acc, names))
    reasons: list[str] = _too_fast(log, acc, h, names, told)
    if not np.all(np.isfinite(log.data)):
        reasons.append(f"the run is not finite from t = {t[np.flatnonzero(~np.isfinite(log.data).all(axis=1))[0]]:.2f} s")
    stops = np.flatnonzero(log.col("fault").astype(np.int64) & STOPPING_FAULTS)
    if st["max_err"] > config.prerun_max_err:
        cause = (f"the robot stopped since t = {t[stops[0]]:.2f} s" if len(stops) and stops[0] < k_err
                 else _held_back(log, config, names, max(k_err - 1, 0)))
        reasons.append(f"the hands cannot follow the path: {st['max_err']:.3g} m from it at "
                       f"t = {st['t_max_err']:.2f} s (prerun.max_err = {config.prerun_max_err:g} m), {cause}, "
                       f"smallest eigenvalue of KK' {eigs[k_err]:.2g} m^2 there{_where_it_left(log, task, config)}")
    if st["min_eig"] < config.kkt_floor:
        reasons.append(f"it passes a singular pose: the smallest eigenvalue of KK' is {st['min_eig']:.2g} m^2 at "
                       f"t = {st['t_min_eig']:.2f} s (faults.kkt_floor = {config.kkt_floor:g} m^2)")
    if st["min_margin"] <= _LIMIT_TOUCH:
        reasons.append(f"joint {st['margin_joint']} reaches its limit at t = {st['t_min_margin']:.2f} s")
    if len(stops):
        code = int(log.col("fault")[stops[0]])
        words = ", ".join(FAULT_WORDS[name] for name, bit in FAULT_BITS.items() if code & bit)
        reasons.append(f"the {scheme} step stops the robot at t = {t[stops[0]]:.2f} s (fault code {code}: {words})")
    return PreRun(task=task.name, reasons=tuple(reasons), checked=checked, steps=steps, **st)


def _unlimited(setup):
    """The pre-run's setup with its law told no acceleration limit: its commands are then what the
    path asks of the servos (module docstring)."""
    field = ParamLayout.for_arms(setup.config.m).field("accel_limit")
    params = setup.params.copy()
    params[field.offset:field.offset + field.size] = NO_ACCEL_LIMIT
    return dataclasses.replace(setup, params=params)


def _accelerations(log, h: float) -> np.ndarray:
    """Each servo's command's change per period from rest, |u_k - u_(k-1)| / h (rows x servos) [rad/s^2]."""
    omega = log.block("omega")
    return np.abs(np.diff(omega, axis=0, prepend=np.zeros((1, omega.shape[1])))) / h


def _servo_names(names: list[str]) -> list[str]:
    return ["left wheel", "right wheel"] + [f"joint {n}" for n in names]


def _accel_need(log, acc: np.ndarray, names: list[str]) -> dict:
    """The largest acceleration a servo's command needs (acc: _accelerations), the servo and the
    time (PreRun's fields)."""
    k, j = np.unravel_index(int(np.argmax(acc)), acc.shape)
    return dict(max_accel=float(acc[k, j]), accel_servo=_servo_names(names)[j], t_max_accel=float(log.col("t")[k]))


def _too_fast(log, acc: np.ndarray, h: float, names: list[str], told: tuple[float, ...]) -> list[str]:
    """The reason to refuse a path that needs more than a servo's told acceleration limit (acc:
    _accelerations; the servo whose need is the largest share of its limit, at the time it is), or none."""
    limit = np.asarray(told or (), dtype=float)
    if not np.any(limit > 0):
        return []
    share = np.where(limit > 0, acc / np.where(limit > 0, limit, 1.0), 0.0)
    k, j = np.unravel_index(int(np.argmax(share)), share.shape)
    if share[k, j] <= 1:
        return []
    servo, t = _servo_names(names)[j], float(log.col("t")[k])
    jump = (f" (it starts at {abs(log.block('omega')[0, j]):.3g} rad/s from rest: a velocity jump, measured "
            f"over the pre-run's {h:g} s period)") if k == 0 else ""
    return [f"{servo} needs {acc[k, j]:.4g} rad/s^2 at t = {t:.2f} s{jump}, accel_limit is {limit[j]:g} rad/s^2 "
            "(slow the path: path.scale / duration, or raise the limit)"]


def _where_it_left(log, task: Task, config: Config) -> str:
    """Where the hand that first left the path by more than prerun.max_err was on a path of the
    user's own: the segment it could not follow (", first left ... in the left hand's segment from
    t = 1 s to t = 1.1 s ..."); "" for the paper's paths."""
    gap = np.abs(log.block("r_p") - log.block("r"))
    per_hand = np.stack([np.linalg.norm(gap[:, 0:3], axis=1), np.linalg.norm(gap[:, 3:6], axis=1)], axis=1)
    k = int(np.flatnonzero(per_hand.max(axis=1) > config.prerun_max_err)[0])
    hand = int(np.argmax(per_hand[k]))
    # the period that ended in row k is the one the hand fell behind in
    t = float(log.col("t")[max(k - 1, 0)])
    where = segment_text(task.path, hand, t)
    return f"; it first left the path at t = {log.col('t')[k]:.2f} s, {where}" if where else ""


def _min_eig(K: np.ndarray) -> float:
    """The smallest eigenvalue of KK' [m^2]."""
    return float(np.linalg.eigvalsh(K @ K.T)[0])


def _held_back(log, config: Config, names: list[str], k: int) -> str:
    """What held the rates back in row k: the channels on their bounds, each at a velocity bound
    or at a joint's position limit (its rate cut so that the joint stops on the limit)."""
    rates = ["left wheel", "right wheel"] + names
    active = np.flatnonzero(log.block("active")[k])
    if not len(active):
        return "no rate on its bound (out of the arms' reach)"
    theta = log.data[k, 6:6 + 2 * config.m]
    h = 1.0 / config.prerun_rate_hz
    omega = log.block("omega")[k]
    at_limit = lambda i: i >= 2 and min(theta[i - 2] - config.theta_min[i - 2],   # noqa: E731
                                        config.theta_max[i - 2] - theta[i - 2]) <= h * abs(omega[i]) + _LIMIT_TOUCH
    cut = [f"{rates[i]} at its {'position limit' if at_limit(i) else 'velocity bound'}" for i in active]
    return f"held back by {', '.join(cut[:4])}" + (f" and {len(cut) - 4} more" if len(cut) > 4 else "")


def check_path(config: Config, task: Task | str, scheme: str = "pcvcc",
               accel_limit: tuple[float, ...] | None = None) -> PreRun:
    """The pre-run of `task` by `scheme` (the servos' told acceleration limits `accel_limit`, as
    `prerun` takes them), raised as PathRefused when the path is refused.

    Raises:
        PathRefused: naming the task and every reason.
    """
    report = prerun(config, task, scheme, accel_limit)
    if not report.ok:
        raise PathRefused(f"task '{report.task}' refused before the run: {'; '.join(report.reasons)} "
                          "(pcvcc run --no-prerun runs it anyway)", value=report.task)
    return report
