"""A task's start, solved when the task is set up: the hand targets of its [initial] turned into
joint angles (pcvcc.model.ik), and its joint targets given from the start ("initial",
{ offset = ... }) resolved from those angles.

load_config keeps a hand target as written (pcvcc.config.schema.Initial), so that a start one arm
cannot reach refuses only the tasks that start there, when one of them is set up (`pcvcc run`,
the pre-run, a backend's setup); generation leaves such a task out of the generated task table
(`runnable_config`). Every reader of a task's start angles takes the task from `solved_task`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from pcvcc.config.fields import FieldReader
from pcvcc.config.schema import Config, Task
from pcvcc.config.source import read_toml_with_origins, resolve_path
from pcvcc.errors import ConfigError, PcvccError, point_text
from pcvcc.model.ik import REACH_TOL, HandSolution, solve_hand
from pcvcc.model.urdf import arm_model

_SIDES = (("left", "l"), ("right", "r"))


def solved_task(config: Config, task: Task | str) -> Task:
    """`task` (or the task of that name) with its start angles and its joint targets known.

    Raises:
        ConfigError: in one line, naming the task, each hand target its arm cannot reach (its key
            and the file it came from), how far out of reach it is, and what to change.
    """
    task = config.task(task) if isinstance(task, str) else task
    initial = task.initial
    if initial.solved:   # given as angles, or solved already
        return task
    theta, problems, failed = {}, [], []
    for side, x in _SIDES:
        theta[x] = getattr(initial, f"theta_{x}")
        hand = getattr(initial, f"hand_{x}")
        if theta[x] or not hand:
            continue
        arm = getattr(config, side)
        sol = solve_hand(arm, hand, seed=getattr(initial, f"seed_{x}"), min_eig=config.kkt_floor)
        if sol.reached:
            theta[x] = tuple(float(v) for v in sol.theta)
        else:
            problems.append(_unreached(config, task, side, x, sol))
            failed.append(x)
    if problems:
        raise ConfigError(f"task {task.name!r} cannot start: {'; '.join(problems)}; {_advice(config, task, failed)}",
                          value=task.name)
    target = task.target
    joint_targets = {}
    for x in ("l", "r"):
        offset = getattr(target, f"offset_{x}p")
        joint_targets[f"theta_{x}p"] = getattr(target, f"theta_{x}p") if offset is None else \
            tuple(s + o for s, o in zip(theta[x], offset))
        joint_targets[f"offset_{x}p"] = None
    return dataclasses.replace(task, initial=dataclasses.replace(initial, theta_l=theta["l"], theta_r=theta["r"]),
                               target=dataclasses.replace(target, **joint_targets))


def solved_tasks(config: Config) -> tuple[dict[str, Task], dict[str, str]]:
    """Every task of the config whose start its arms can take, solved, and for each other task
    why it cannot start (solved_task's message)."""
    solved, refused = {}, {}
    for name in config.tasks:
        try:
            solved[name] = solved_task(config, name)
        except ConfigError as exc:
            refused[name] = str(exc)
    return solved, refused


def runnable_config(config: Config) -> Config:
    """`config` with only the tasks whose start its arms can take, each solved: what generation
    generates (a task left out refuses its run with solved_task's message).

    Raises:
        ConfigError: no task can start (the first task's reason).
    """
    solved, refused = solved_tasks(config)
    if not solved:
        raise ConfigError(next(iter(refused.values())))
    return dataclasses.replace(config, tasks=solved)


def _unreached(config: Config, task: Task, side: str, x: str, sol: HandSolution) -> str:
    """Why arm `side`'s hand target of `task` has no start pose: at a singular pose only, or out
    of reach by how far (and the nearest point it reaches)."""
    arm = getattr(config, side)
    info = arm_model(arm).info
    arm_text = f"the {side} arm ({Path(arm.urdf).name}, '{info.base}' to '{info.frame}')"
    target = point_text(getattr(task.initial, f"hand_{x}")) + " m"
    where = _label(config, task, f"hand_{x}")
    if sol.distance <= 10 * REACH_TOL:
        return (f"{where}: {target} is reached by {arm_text} only at a singular pose (smallest eigenvalue of J J' "
                f"{sol.min_eig:.2g} m^2, below faults.kkt_floor = {config.kkt_floor:g})")
    return (f"{where}: {target} is out of reach of {arm_text} by {sol.distance:.3g} m (nearest reachable point "
            f"{point_text(sol.point, resolution=1e-3)} m)")


def _advice(config: Config, task: Task, failed: list[str]) -> str:
    """What to change so that the task can start: the hand targets (of the sides `failed`), given
    in each arm's base frame; for a hexagon, whose size both hands' start points set, both hands
    or where the arms stand."""
    hexagon = task.path.kind == "hexagon"
    keys = " and ".join(_key(config, task, f"hand_{x}") for x in (("l", "r") if hexagon else failed))
    if hexagon:
        return (f"the hexagon runs through both hands' starts, its radius half their distance: move the hands "
                f"({keys}, each in its arm's base frame) within reach; closer together makes the hexagon smaller, "
                "and the mounts (platform.y_l, platform.y_r) moved inward let them move inward by as much with the "
                "hexagon in place")
    return f"move {keys} (in the arm's base frame) within reach, away from singular poses"


def _key(config: Config, task: Task, key: str) -> str:
    """The config key that gave `task`'s start value `key`: the task's own initial table's, or
    the top-level [initial]'s it inherits."""
    try:
        data = read_toml_with_origins(resolve_path(config.source, Path.cwd()))[0]
    except PcvccError:   # a config made in code, not read from its source
        return f"tasks.{task.name}.initial.{key}"
    own = data.get("tasks", {}).get(task.name, {}).get("initial", {})
    return f"tasks.{task.name}.initial.{key}" if isinstance(own, dict) and key in own else f"initial.{key}"


def _label(config: Config, task: Task, key: str) -> str:
    """_key, with the file the value came from when another file than the config's set it."""
    where = _key(config, task, key)
    try:
        path = resolve_path(config.source, Path.cwd())
        origins = read_toml_with_origins(path)[2]
    except PcvccError:
        return where
    return FieldReader(config.source, path, origins).label(where)
