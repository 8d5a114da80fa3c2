"""The Python plant's geometry: the kinematic plant advanced and measured in Python.

Its motion is the world's formula (pcvcc.tasks.world.servo_step) for the ideal plant: the
command applied at once, no slip, no saturation. It measures r with Pinocchio's numeric
kinematics, not the symbolic model, so that each checks the other, and draws the robot. Both
evaluate the same chain model (pcvcc.model.urdf.arm_model: joints off the chain locked,
continuous joints revolute, placements snapped), placed on the platform by the mount offsets and
each arm's mount_rpy.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pcvcc.config.schema import IDEAL, Config, PlantSpec
from pcvcc.model.platform import mount_rotation
from pcvcc.model.urdf import arm_model
from pcvcc.tasks.world import PLANT_SUBSTEPS, servo_step, world_layout, world_parameters


def rotation(mu: float) -> np.ndarray:
    """B(mu) of Eq. 6, numeric."""
    c, s = np.cos(mu), np.sin(mu)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Plant:
    """Kinematic plant of the double-arm mobile robot.

    Args:
        config: the robot.
        substeps: RK4 steps per hold period.
    """

    def __init__(self, config: Config, substeps: int = PLANT_SUBSTEPS):
        self.config = config
        self.m = config.m
        self.substeps = substeps
        self._ideal = world_layout(config.m).unpack(world_parameters(config, PlantSpec(name=IDEAL)))
        pf = config.platform
        self._mounts = (np.array([pf.x_l, pf.y_l, pf.z_m]), np.array([pf.x_r, -pf.y_r, pf.z_m]))
        self._rotations = tuple(mount_rotation(arm.mount_rpy) for arm in (config.left, config.right))
        self._arms = []
        for arm in (config.left, config.right):
            chain = arm_model(arm)
            self._arms.append((chain.model, chain.model.createData(), chain.frame_id))

    def advance(self, q: np.ndarray, omega: np.ndarray, h: float) -> np.ndarray:
        """q after holding omega for h seconds."""
        return servo_step(q, omega, omega, self._ideal, h, self.config.platform, substeps=self.substeps)[0]

    def mount_points(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """s_l, s_r in the world [m]."""
        B = rotation(q[2])
        base = np.array([q[0], q[1], 0.0])
        return base + B @ self._mounts[0], base + B @ self._mounts[1]

    def measure(self, q: np.ndarray) -> np.ndarray:
        """r (6): both end-effector points in the world, from Pinocchio's numeric kinematics."""
        m = self.m
        B = rotation(q[2])
        out = []
        for (model, data, frame), s, Rm, theta in zip(self._arms, self.mount_points(q), self._rotations,
                                                      (q[5:5 + m], q[5 + m:5 + 2 * m])):
            pin.framesForwardKinematics(model, data, np.ascontiguousarray(theta))
            out.append(B @ (Rm @ data.oMf[frame].translation) + s)
        return np.concatenate(out)

    def arm_points(self, q: np.ndarray) -> list[np.ndarray]:
        """For drawing: each arm's mount, joint origins and end-effector in the world, (k, 3)."""
        m = self.m
        B = rotation(q[2])
        chains = []
        for (model, data, frame), s, Rm, theta in zip(self._arms, self.mount_points(q), self._rotations,
                                                      (q[5:5 + m], q[5 + m:5 + 2 * m])):
            pin.framesForwardKinematics(model, data, np.ascontiguousarray(theta))
            pts = [np.zeros(3)] + [data.oMi[j].translation for j in range(1, model.njoints)]
            pts.append(data.oMf[frame].translation)
            chains.append(np.array([B @ (Rm @ p) + s for p in pts]))
        return chains

    def footprint(self, q: np.ndarray) -> np.ndarray:
        """For drawing: the platform's outline at axle height, (5, 3), closed."""
        pf = self.config.platform
        B = rotation(q[2])
        base = np.array([q[0], q[1], 0.0])
        back = -max(pf.x_l, pf.x_r) * 0.6
        corners = [(pf.x_l, pf.y_l), (back, pf.y_l), (back, -pf.y_r), (pf.x_r, -pf.y_r), (pf.x_l, pf.y_l)]
        return np.array([base + B @ np.array([x, y, 0.0]) for x, y in corners])
