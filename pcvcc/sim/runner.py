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


def run_python(setup: TaskSetup, *, progress: Progress | None = None) -> RunLog:
    """Run the task closed-loop: the controller every period, omega held over it by the plant.

    Args:
        setup: the resolved task.
        progress: called as progress(k, total) now and then.
    """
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
