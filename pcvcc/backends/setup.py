"""A task resolved for a run: what every backend starts from (initial state, parameters, the
desired path and the controller step at the run's rate)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.config.schema import IDEAL, MUJOCO, Config, PlantSpec, Task
from pcvcc.config.starts import solved_task
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.param_check import refused_entries
from pcvcc.controller.params import ParamLayout, param_ranges, task_parameters
from pcvcc.controller.step import config_step
from pcvcc.errors import ConfigError
from pcvcc.tasks.paths import path_function
from pcvcc.tasks.robots import initial_configuration, robot_for
from pcvcc.tasks.schemes import SCHEMES


@dataclass(frozen=True)
class TaskSetup:
    """Everything a run of one task needs, built once.

    Attributes:
        config: the robot's config at the run's rate (its period is the run's h).
        task: the task.
        scheme: "pcvcc" or "min-norm".
        plant: the plant the run is against (the law is told its `controller` settings).
        q0: initial configuration (5 + 2m).
        r0: both hands' start points (6) [m].
        params: the step's parameter vector.
        path: t -> (r_p, dr_p).
        step: the controller step at period h.
    """

    config: Config
    task: Task
    scheme: str
    plant: PlantSpec
    q0: np.ndarray
    r0: np.ndarray
    params: np.ndarray
    path: ca.Function
    step: ca.Function

    @property
    def h(self) -> float:
        """Control period [s]."""
        return self.config.period

    @property
    def steps(self) -> int:
        """Control periods in the task."""
        return self.config.periods(self.task)

    def initial_memory(self) -> np.ndarray:
        """The step's memory at the start: zeros (pcvcc.controller.memory)."""
        return np.zeros(memory_layout(self.config.m, self.config.max_delay_periods).size)


def setup_task(config: Config, task_name: str, *, scheme: str = "pcvcc", rate_hz: float | None = None,
               plant: str = IDEAL) -> TaskSetup:
    """Resolve a task: initial state, parameters, desired path and the step at the rate.

    Args:
        config: the robot.
        task_name: the task.
        scheme: "pcvcc" or "min-norm".
        rate_hz: control rate (default: the config's); another rate is another model
            (Config.at_rate).
        plant: the plant of the config's plant table to run against.

    Raises:
        ConfigError: the task's start cannot be taken by its arms (pcvcc.config.starts), or its
            parameters are ones the step refuses.
    """
    if scheme not in SCHEMES:
        raise ConfigError(f"unknown scheme {scheme!r}", value=scheme, allowed=SCHEMES)
    config = config.at_rate(rate_hz)
    task = solved_task(config, task_name)   # a start given as hand targets is solved (and refused) here
    spec = config.plant(plant)
    # the config checked its own rate; another --rate must fit the physics too
    if spec.kind == MUJOCO and spec.mujoco.substeps(config.period) is None:
        raise ConfigError(f"plant {plant!r}: its physics timestep {spec.mujoco.timestep:g} s does not divide the "
                          f"control period {config.period:g} s (rate {config.rate_hz:g} Hz)", value=config.rate_hz)
    model = robot_for(config)
    q0 = initial_configuration(config, task.initial)
    r0 = np.asarray(model.r(q0)).ravel()
    params = task_parameters(config, task, scheme=scheme, settings=spec.controller)
    check_parameters(config, params, f"task {task_name!r} on plant {plant!r}")
    return TaskSetup(config=config, task=task, scheme=scheme, plant=spec, q0=q0, r0=r0, params=params,
                     path=path_function(task.path, task.duration, r0),
                     step=config_step(config, model, task.solver))


def check_parameters(config: Config, params: np.ndarray, what: str) -> None:
    """Refuse a parameter vector the generated check refuses (the step assumes them valid), naming
    each refused entry and its range.

    Raises:
        ConfigError: one line per refused field.
    """
    bad = refused_entries(config, params)
    if not bad:
        return
    layout = ParamLayout.for_arms(config.m)
    ranges = param_ranges(config.max_delay_periods)
    lines = []
    for f in layout.fields:
        idx = [i - f.offset for i in bad if f.offset <= i < f.offset + f.size]
        if idx:
            entries = "" if f.size == 1 else f" entries {', '.join(str(i + 1) for i in idx)}"
            values = ", ".join(f"{params[f.offset + i]:.6g}" for i in idx)
            lines.append(f"{f.name}{entries} = {values} (allowed: {ranges[f.name].words()})")
    raise ConfigError(f"{what}: the controller parameters are refused: " + "; ".join(lines), value=bad)


def hold_periods(hold: int | None) -> int:
    """`hold` as a whole number of periods >= 1 (None: one period).

    Raises:
        ConfigError: it is not a whole number >= 1.
    """
    if hold is None:
        return 1
    if isinstance(hold, bool) or not isinstance(hold, (int, np.integer)) or hold < 1:
        raise ConfigError(f"hold {hold!r} must be a whole number of periods >= 1", value=hold, allowed="1, 2, ...")
    return int(hold)
