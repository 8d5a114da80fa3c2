"""The world a run's plant is: the kinematic one (pcvcc.tasks.world) or the robot in MuJoCo."""

from __future__ import annotations

import numpy as np

from pcvcc.config.schema import MUJOCO, Config, PlantSpec
from pcvcc.tasks.world import World


def make_world(config: Config, plant: PlantSpec, q0: np.ndarray):
    """A new run's world for `plant`: World or MujocoWorld (both: q, read, advance, truth)."""
    if plant.kind == MUJOCO:
        from pcvcc.physics.mujoco_world import MujocoWorld   # imports mujoco only for a MuJoCo plant

        return MujocoWorld(config, plant, q0)
    return World(config, plant, q0)
