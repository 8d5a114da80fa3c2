"""Closed-loop runs of a task with the Python backend: the CasADi step against the Python plant."""

from __future__ import annotations

from dataclasses import dataclass
import json
from typing import Callable

import casadi as ca
import numpy as np

from ..config import Config, Task
from ..controller.params import ParamLayout, task_parameters
from ..controller.step import controller_step
from ..errors import ConfigError
from ..model.robot import RobotModel, build_robot, initial_configuration
from .log import RunLog
from .paths import path_function
from .plant import Plant

SCHEMES = ("pcvcc", "min-norm")
Progress = Callable[[int, int], None]


_ROBOTS: dict[str, RobotModel] = {}


def robot_for(config: Config) -> RobotModel:
    """The symbolic model of `config`'s robot, built once per process and robot."""
    key = json.dumps([config.to_dict()[k] for k in ("name", "platform", "left", "right")], sort_keys=True)
    if key not in _ROBOTS:
        _ROBOTS[key] = build_robot(config)
    return _ROBOTS[key]


@dataclass(frozen=True)
class TaskSetup:
    """Everything a run of one task needs, built once."""

    config: Config
    task: Task
    scheme: str
    h: float
    q0: np.ndarray
    r0: np.ndarray
    params: np.ndarray
    path: ca.Function
    step: ca.Function


def setup_task(config: Config, task_name: str, *, scheme: str = "pcvcc",
               rate_hz: float | None = None) -> TaskSetup:
    """Resolve a task: initial state, parameters, desired path and the step at the rate."""
    if scheme not in SCHEMES:
        raise ConfigError(f"unknown scheme {scheme!r}", value=scheme, allowed=SCHEMES)
    rate = config.rate_hz if rate_hz is None else rate_hz
    if not (rate > 0 and np.isfinite(rate)):
        raise ConfigError(f"rate must be a positive number of Hz, got {rate!r}", value=rate)
    task = config.task(task_name)
    model = robot_for(config)
    q0 = initial_configuration(config, task.initial)
    r0 = np.asarray(model.r(q0)).ravel()
    layout = ParamLayout.for_arms(config.m)
    h = 1.0 / rate
    return TaskSetup(config=config, task=task, scheme=scheme, h=h, q0=q0, r0=r0,
                     params=task_parameters(config, task, scheme=scheme),
                     path=path_function(task.path, task.duration, r0),
                     step=controller_step(model, layout, h, task.solver))


def steps_of(setup: TaskSetup) -> int:
    return int(round(setup.task.duration / setup.h))


def run_python(setup: TaskSetup, *, progress: Progress | None = None, hold: int = 1) -> RunLog:
    """Run the task closed-loop: the controller every period, omega held over it by the plant.

    Args:
        setup: the resolved task.
        progress: called as progress(k, total) now and then.
        hold: communication step in periods (>= 1). 1 is the harness's loop, one row per period;
            k > 1 is the FMU's doStep of k periods with the measurement held (see run_python_hold).
    """
    if hold != 1:
        return run_python_hold(setup, hold, progress=progress)
    plant = Plant(setup.config)
    m = setup.config.m
    n_steps = steps_of(setup)
    h = setup.h
    q = setup.q0.copy()
    s = np.zeros(6)
    rows = []
    mon = np.zeros(2)
    for k in range(n_steps + 1):
        t = k * h
        r = plant.measure(q)
        r_p, dr_p = (np.asarray(v).ravel() for v in setup.path(t))
        # seq = k + 1: every period brings a fresh measurement (mon starts at zeros)
        omega, s_next, mon, fault, _, active, _, _ = (
            np.asarray(v).ravel() for v in setup.step(t, q, s, r_p, dr_p, setup.params, k + 1, mon))
        s_l = plant.mount_points(q)[0]
        rows.append(np.concatenate([[t], q, s, omega, r, r_p, [np.linalg.norm(r_p - r)],
                                    s_l[:2], active, fault]))
        if k < n_steps:
            q = plant.advance(q, omega, h)
            s = s_next
        if progress is not None and (k % 500 == 0 or k == n_steps):
            progress(k, n_steps)
    return RunLog(m=m, data=np.array(rows), meta=dict(task=setup.task.name, scheme=setup.scheme,
                                                      rate_hz=1.0 / h, backend="python"))


def hold_periods(setup: TaskSetup, comm_step: float | None) -> int:
    """The communication step `comm_step` [s] as a whole number of periods (None: one period).

    Raises:
        ConfigError: it is not a positive whole number of periods (within 1e-6 of one).
    """
    if comm_step is None:
        return 1
    k = round(comm_step / setup.h) if np.isfinite(comm_step) and comm_step > 0 else 0
    if k < 1 or abs(comm_step / setup.h - k) > 1e-6:
        raise ConfigError(f"communication step {comm_step!r} s is not a whole number of control periods "
                          f"h = {setup.h:g} s", value=comm_step, allowed=f"k * {setup.h:g} s, k = 1, 2, ...")
    return k


def advance_held(plant: Plant, q: np.ndarray, omega: np.ndarray, h: float, periods: int) -> np.ndarray:
    """q after holding omega for `periods` control periods, integrated period by period (the
    same RK4 steps as `periods` one-period holds)."""
    for _ in range(periods):
        q = plant.advance(q, omega, h)
    return q


def run_python_hold(setup: TaskSetup, hold: int, *, progress: Progress | None = None) -> RunLog:
    """The task closed-loop with a communication step of `hold` periods: the FMU's semantics.

    At each communication point t_n = n hold h (n = 0 .. steps // hold) the plant is measured;
    then the controller step runs at t_n + j h, j = 0 .. hold-1, with that held measurement, the
    path evaluated at each internal time, s and mon evolving, and the step's seq advancing every
    period (the measurement is fresh at every communication point). The last internal step's
    omega is held by the plant over [t_n, t_n + hold h]. One log row per communication point:
    q, r, r_p and s_l at t_n, s as the first internal step got it, omega, active and fault of
    the last internal step. firmware_sim/fmu2.c's doStep is this loop in C; with hold = 1 it is
    run_python's.

    Args:
        setup: the resolved task.
        hold: periods per communication step (>= 1).
        progress: called as progress(n, total) now and then.
    """
    if not (isinstance(hold, (int, np.integer)) and hold >= 1):
        raise ConfigError(f"hold must be a whole number of periods >= 1, got {hold!r}", value=hold)
    hold = int(hold)
    plant = Plant(setup.config)
    m = setup.config.m
    h = setup.h
    n_comm = steps_of(setup) // hold
    q = setup.q0.copy()
    s = np.zeros(6)
    mon = np.zeros(2)
    seq = 0
    rows = []
    for n in range(n_comm + 1):
        k0 = n * hold
        t_n = k0 * h
        r = plant.measure(q)
        r_p_n, _ = (np.asarray(v).ravel() for v in setup.path(t_n))
        s_row = s
        for j in range(hold):
            t = (k0 + j) * h
            r_p, dr_p = (np.asarray(v).ravel() for v in setup.path(t))
            seq += 1
            omega, s, mon, fault, _, active, _, _ = (
                np.asarray(v).ravel() for v in setup.step(t, q, s, r_p, dr_p, setup.params, seq, mon))
        s_l = plant.mount_points(q)[0]
        rows.append(np.concatenate([[t_n], q, s_row, omega, r, r_p_n, [np.linalg.norm(r_p_n - r)],
                                    s_l[:2], active, fault]))
        if n < n_comm:
            q = advance_held(plant, q, omega, h, hold)
        if progress is not None and (n % 100 == 0 or n == n_comm):
            progress(n, n_comm)
    return RunLog(m=m, data=np.array(rows), meta=dict(task=setup.task.name, scheme=setup.scheme,
                                                      rate_hz=1.0 / h, backend="python", hold=hold,
                                                      comm_step_s=hold * h))
