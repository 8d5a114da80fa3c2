"""The kinematic pre-run: can the robot follow a task's path? `pcvcc run` asks before it starts.

A path the robot cannot follow (a point out of reach, a pose where K loses rank, a joint driven
into its limit) does not make a run fail by itself: the controller holds omega on its bounds
for thousands of periods and leaves centimetres of error. So before a run the path is followed
kinematically, at config.prerun_rate_hz: each period, omega = K^+ (r_p(t + h) - r) / h, the
minimum-norm rates that land on the next path point, cut to the velocity bounds and so that no
joint passes its limit (as the step cuts them), integrated by the plant's own formula. Along the
way it measures the tracking error, the smallest eigenvalue of KK' and each joint's distance to
its limits. The path is refused, with the reason, when the error exceeds config.prerun_max_err,
when KK' drops below faults.kkt_floor (the step would flag K as near singular), or when a joint
reaches a limit. A task without a path (the adjust solver) is refused when a joint target lies
outside the joint's limits. A path that repeats (path.period > 0) is checked over one period.

This is a check of the kinematics, not a prediction of the run's figures: the real controller
moves the platform and the null space differently, and only tracks far better than 1 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pcvcc.config.schema import Config, Task
from pcvcc.errors import PcvccError
from pcvcc.model.urdf import inspect_arm
from pcvcc.tasks.paths import path_function
from pcvcc.tasks.robots import initial_configuration, robot_for
from pcvcc.tasks.plant import Plant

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
            f"nearest joint limit {self.min_margin:.3g} rad ({self.margin_joint}, t = {self.t_min_margin:.2f} s)"
        return (f"{head} (pre-run of {self.checked:g} s: max |r_p - r| {self.max_err:.2e} m at t = "
                f"{self.t_max_err:.2f} s, min eig KK' {self.min_eig:.3g} m^2 at t = {self.t_min_eig:.2f} s, {margin})")

    def to_json(self) -> dict:
        """Plain JSON (null for a figure there is none of: no path, no joint limits)."""
        finite = lambda v: v if np.isfinite(v) else None  # noqa: E731
        return dict(ok=self.ok, reasons=list(self.reasons), max_err=self.max_err, t_max_err=self.t_max_err,
                    min_eig=finite(self.min_eig), t_min_eig=self.t_min_eig, min_margin=finite(self.min_margin),
                    margin_joint=self.margin_joint, t_min_margin=self.t_min_margin, checked_s=self.checked,
                    steps=self.steps)


def prerun(config: Config, task: Task | str) -> PreRun:
    """Follow `task`'s path kinematically (see the module docstring) and say whether it can be."""
    task = config.task(task) if isinstance(task, str) else task
    names = [f"{side} '{n}'" for side, arm in (("left", config.left), ("right", config.right))
             for n in inspect_arm(arm).joint_names]
    lo, hi = np.array(config.theta_min), np.array(config.theta_max)
    if task.path.kind == "none":
        target = np.concatenate([task.target.theta_lp, task.target.theta_rp])
        out = [f"target {n} = {v:g} rad is outside its range [{a:g}, {b:g}]"
               for n, v, a, b in zip(names, target, lo, hi) if not a <= v <= b]
        return PreRun(task=task.name, reasons=tuple(out))

    model = robot_for(config)
    q = initial_configuration(config, task.initial)
    r0 = np.asarray(model.r(q)).ravel()
    path = path_function(task.path, task.duration, r0)
    h = 1.0 / config.prerun_rate_hz
    checked = min(task.duration, task.path.period) if task.path.period > 0 else task.duration
    steps = max(1, int(round(checked / h)))
    w_lo, w_hi = np.array(config.omega_min), np.array(config.omega_max)
    m2 = 2 * config.m
    rates = ["left wheel", "right wheel"] + names
    st = dict(max_err=0.0, t_max_err=0.0, min_eig=np.inf, t_min_eig=0.0, min_margin=np.inf, margin_joint="",
              t_min_margin=0.0)
    reasons: list[str] = []
    cut: list[str] = []           # what limited the rates in the last period
    cause: list[str] = []         # ... in the period before the largest error
    eig_at_err = np.inf           # KK''s smallest eigenvalue there
    r_next = np.asarray(path(0.0)[0]).ravel()
    plant = Plant(config)   # the exact plant
    for k in range(steps + 1):
        t = k * h
        r_p = r_next
        r, K = (np.asarray(v) for v in model.kinematics(q)[0:2])
        r = r.ravel()
        if not (np.all(np.isfinite(r_p)) and np.all(np.isfinite(K))):
            reasons.append(f"the path or the kinematics is not finite at t = {t:.2f} s")
            break
        err = float(np.linalg.norm(r_p - r))
        A = K @ K.T
        eig = float(np.linalg.eigvalsh(A)[0])
        if err > st["max_err"]:
            st.update(max_err=err, t_max_err=t)
            cause, eig_at_err = cut, eig
        if eig < st["min_eig"]:
            st.update(min_eig=eig, t_min_eig=t)
        theta = q[5:5 + m2]
        margins = np.minimum(theta - lo, hi - theta)
        j = int(np.argmin(margins))
        if margins[j] < st["min_margin"]:
            st.update(min_margin=float(margins[j]), margin_joint=names[j], t_min_margin=t)
        if k == steps:
            break
        r_next = np.asarray(path(t + h)[0]).ravel()
        # minimum-norm rates onto the next path point; the tiny ridge only keeps a singular K finite
        wanted = K.T @ np.linalg.solve(A + 1e-12 * np.eye(6), (r_next - r) / h)
        j_lo = np.clip((lo - theta) / h, w_lo[2:], w_hi[2:])
        j_hi = np.clip((hi - theta) / h, w_lo[2:], w_hi[2:])
        b_lo, b_hi = np.r_[w_lo[:2], j_lo], np.r_[w_hi[:2], j_hi]
        omega = np.clip(wanted, b_lo, b_hi)
        at_limit = (b_lo > w_lo) | (b_hi < w_hi)
        cut = [f"{rates[i]} at its {'position limit' if at_limit[i] else 'velocity bound'}"
               for i in np.flatnonzero((wanted < b_lo - 1e-12) | (wanted > b_hi + 1e-12))]
        q = plant.advance(q, omega, h)

    if st["max_err"] > config.prerun_max_err:
        why = (f"held back by {', '.join(cause[:4])}" + (f" and {len(cause) - 4} more" if len(cause) > 4 else "")
               if cause else "out of the arms' reach")
        reasons.append(f"the hands cannot follow the path: {st['max_err']:.3g} m from it at "
                       f"t = {st['t_max_err']:.2f} s (prerun.max_err = {config.prerun_max_err:g} m), {why}, "
                       f"smallest eigenvalue of KK' {eig_at_err:.2g} m^2 there")
    if st["min_eig"] < config.kkt_floor:
        reasons.append(f"it passes a singular pose: the smallest eigenvalue of KK' is {st['min_eig']:.2g} m^2 at "
                       f"t = {st['t_min_eig']:.2f} s (faults.kkt_floor = {config.kkt_floor:g} m^2)")
    if st["min_margin"] <= _LIMIT_TOUCH:
        reasons.append(f"joint {st['margin_joint']} reaches its limit at t = {st['t_min_margin']:.2f} s")
    return PreRun(task=task.name, reasons=tuple(reasons), checked=checked, steps=steps, **st)


def check_path(config: Config, task: Task | str) -> PreRun:
    """The pre-run of `task`, raised as PathRefused when the path is refused.

    Raises:
        PathRefused: naming the task and every reason.
    """
    report = prerun(config, task)
    if not report.ok:
        raise PathRefused(f"task '{report.task}' refused before the run: {'; '.join(report.reasons)} "
                          "(pcvcc run --no-prerun runs it anyway)", value=report.task)
    return report
