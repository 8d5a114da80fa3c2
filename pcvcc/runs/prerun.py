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

The pre-run samples ten times more coarsely than a 1 kHz run, so its error is larger than the
run's (about 1e-5 m where the run tracks to 1e-6 m) and its verdict is about the path and the
law's use of the null space, not a forecast of the run's figures; a run that ends off the path
says so with its own exit code (pcvcc.cli, EXIT_OFF_PATH).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task
from pcvcc.config.schema import IDEAL, Config, Task
from pcvcc.config.starts import solved_task
from pcvcc.controller.faults import FAULT_BITS, FAULT_WORDS, STOPPING_FAULTS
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
                    steps=self.steps)


def prerun(config: Config, task: Task | str, scheme: str = "pcvcc") -> PreRun:
    """Run `task` by its own step on the exact plant (see the module docstring) and say whether
    its path can be followed.

    Args:
        config: the robot.
        task: the task or its name (a task of `config`).
        scheme: the run's scheme ("pcvcc" or "min-norm").
    """
    task = solved_task(config, task)
    names = [f"{side} '{n}'" for side, arm in (("left", config.left), ("right", config.right))
             for n in inspect_arm(arm).joint_names]
    lo, hi = np.array(config.theta_min), np.array(config.theta_max)
    if task.path.kind == "none":
        target = np.concatenate([task.target.theta_lp, task.target.theta_rp])
        out = [f"target {n} = {v:g} rad is outside its range [{a:g}, {b:g}]"
               for n, v, a, b in zip(names, target, lo, hi) if not a <= v <= b]
        return PreRun(task=task.name, reasons=tuple(out))

    setup = setup_task(config, task.name, scheme=scheme, rate_hz=config.prerun_rate_hz, plant=IDEAL)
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
    st = dict(max_err=float(err[k_err]), t_max_err=float(t[k_err]), min_eig=float(eigs[k_eig]),
              t_min_eig=float(t[k_eig]), min_margin=float(margins[k_margin, j_margin]) if m2 else np.inf,
              margin_joint=names[j_margin] if m2 else "", t_min_margin=float(t[k_margin]))
    reasons: list[str] = []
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


def check_path(config: Config, task: Task | str, scheme: str = "pcvcc") -> PreRun:
    """The pre-run of `task` by `scheme`, raised as PathRefused when the path is refused.

    Raises:
        PathRefused: naming the task and every reason.
    """
    report = prerun(config, task, scheme)
    if not report.ok:
        raise PathRefused(f"task '{report.task}' refused before the run: {'; '.join(report.reasons)} "
                          "(pcvcc run --no-prerun runs it anyway)", value=report.task)
    return report
