"""The configured robot: its symbolic model (built once per process and robot) and where a task
starts it."""

from __future__ import annotations

import json

import numpy as np

from pcvcc.config.schema import Config, Initial
from pcvcc.model.robot import RobotModel, build_robot

_ROBOTS: dict[str, RobotModel] = {}


def robot_for(config: Config) -> RobotModel:
    """The symbolic model of `config`'s robot, built once per process and robot."""
    key = json.dumps([config.to_dict()[k] for k in ("name", "platform", "left", "right")], sort_keys=True)
    if key not in _ROBOTS:
        _ROBOTS[key] = build_robot(config.name, config.platform, config.left, config.right)
    return _ROBOTS[key]


def initial_configuration(config: Config, initial: Initial) -> np.ndarray:
    """q(0): wheels at 0, the platform placed so that s_l starts at (x_sl, y_sl) with heading mu.

    Raises:
        ValueError: the start's angles are not known yet (a hand target not solved: take the
            task from pcvcc.config.starts.solved_task).
    """
    if not initial.solved:
        raise ValueError(f"a start given as hand targets ({initial.hand_l}, {initial.hand_r}) is not solved: "
                         "take the task from pcvcc.config.starts.solved_task")
    pf = config.platform
    c, s = np.cos(initial.mu), np.sin(initial.mu)
    x_sp = initial.x_sl - (c * pf.x_l - s * pf.y_l)
    y_sp = initial.y_sl - (s * pf.x_l + c * pf.y_l)
    return np.concatenate([[x_sp, y_sp, initial.mu, 0.0, 0.0], initial.theta_l, initial.theta_r])
