"""A run's plant in MuJoCo, behind the kinematic World's interface (pcvcc.tasks.world.World):
`q`, `read()`, `advance(u, h, periods)`, `truth(plant)`. The Python and FMU backends get it from
pcvcc.physics.worlds.make_world and run it as they run the kinematic one.

- Motion: each control period the command (cut to the plant's `velocity_limit`, if any) is the
  velocity servos' target for the period's `substeps` physics steps.
- Truth: q is read from the simulation (the axle midpoint's x, y and the chassis heading from the
  chassis body, wheel and joint angles from their joints); the hands and s_l are MuJoCo's own
  sites, so a platform that sinks into the floor or pitches shows in every metric, though the
  controller's kinematic model knows nothing of it.
- Readings: the plant's sensors on top of that q (pcvcc.tasks.world.Sensors: encoders, noise,
  odometry, delay), exactly as for the kinematic world.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pcvcc.config.schema import Config, PlantSpec
from pcvcc.physics.scene import Scene, build_scene
from pcvcc.tasks.world import NO_LIMIT, Sensors

_SCENES: dict[tuple, Scene] = {}


def scene_for(config: Config, plant: PlantSpec) -> Scene:
    """The compiled model of `plant` for `config`, built once per process."""
    key = (repr(config.to_dict()), plant.name, repr(plant.mujoco))
    if key not in _SCENES:
        _SCENES[key] = build_scene(config, plant.mujoco)
    return _SCENES[key]


class MujocoWorld:
    """One run's MuJoCo plant.

    Args:
        config: the robot (at the run's rate).
        plant: a plant of kind "mujoco".
        q0: the initial configuration: the robot is placed there at rest, settled on its
            contacts with its servos holding the arms (Scene.settle, the plant's settle_s).
    """

    def __init__(self, config: Config, plant: PlantSpec, q0: np.ndarray):
        self.config, self.plant = config, plant
        self.scene = scene_for(config, plant)
        self.data = mujoco.MjData(self.scene.model)
        self.scene.settle(self.data, np.asarray(q0, dtype=float), plant.mujoco.settle_s)
        self.q = np.array(q0, dtype=float)
        self.sensors = Sensors(config, plant, q0)
        self.periods, self.t = 0, 0.0   # the periods advanced and the time now [s]
        self._limit = np.asarray(plant.velocity_limit or (NO_LIMIT,) * config.n_omega, dtype=float)

    def read(self) -> tuple[np.ndarray, int, float]:
        """A reading of the simulated state now, as the controller gets it (Sensors.read)."""
        return self.sensors.read(self.q)

    def advance(self, u: np.ndarray, h: float, periods: int = 1) -> None:
        """Hold the command u for `periods` control periods of h seconds (h must be the config's
        period, which the physics step divides)."""
        if abs(h - self.config.period) > 1e-12 * self.config.period:
            raise ValueError(f"the MuJoCo plant steps periods of {self.config.period} s, not {h}")
        scene, data = self.scene, self.data
        data.ctrl[scene.actuators] = np.clip(np.asarray(u, dtype=float), -self._limit, self._limit)
        for _ in range(periods):
            mujoco.mj_step(scene.model, data, nstep=scene.substeps)
            self.q = scene.configuration(data, self.q[2])
            self.periods += 1
            self.t = self.periods * h
        # mj_step leaves the sites where they were before its last integration: place them at the
        # new qpos (kinematics only; the next step recomputes everything from qpos and qvel)
        mujoco.mj_kinematics(scene.model, data)

    def truth(self, plant=None) -> tuple[np.ndarray, np.ndarray]:
        """Both hand points (6) and s_l (3) in the world, as MuJoCo has them [m]."""
        return self.scene.hands(self.data), self.scene.mounts(self.data)[0]
