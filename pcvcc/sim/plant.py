"""The Python plant: the robot's kinematics integrated under a zero-order hold, measured with
Pinocchio's numeric kinematics (not the symbolic model, so that each checks the other)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..config import Config


class Plant:
    """Kinematic plant of the double-arm mobile robot.

    Args:
        config: the robot.
        substeps: RK4 steps per hold period.
    """

    def __init__(self, config: Config, substeps: int = 4):
        self.config = config
        self.m = config.m
        self.substeps = substeps
        pf = config.platform
        self._v = pf.r_w / 2.0                 # forward speed per wheel rate (Eq. 1)
        self._w = pf.r_w / (2.0 * pf.a)        # turn rate per wheel-rate difference (Eq. 3)
        self._mounts = (np.array([pf.x_l, pf.y_l, pf.z_m]), np.array([pf.x_r, -pf.y_r, pf.z_m]))
        self._arms = []
        for arm in (config.left, config.right):
            model = pin.buildModelFromUrdf(str(arm.urdf))
            self._arms.append((model, model.createData(), model.getFrameId(arm.frame)))

    def derivative(self, q: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """q' = N(q) omega: nonholonomic platform, wheels and joints integrate their rates."""
        mu = q[2]
        v = self._v * (omega[0] + omega[1])
        dq = np.empty_like(q)
        dq[0] = v * np.cos(mu)
        dq[1] = v * np.sin(mu)
        dq[2] = self._w * (omega[1] - omega[0])
        dq[3:] = omega
        return dq

    def advance(self, q: np.ndarray, omega: np.ndarray, h: float) -> np.ndarray:
        """q after holding omega for h seconds (classic RK4, `substeps` steps)."""
        dt = h / self.substeps
        for _ in range(self.substeps):
            k1 = self.derivative(q, omega)
            k2 = self.derivative(q + dt / 2 * k1, omega)
            k3 = self.derivative(q + dt / 2 * k2, omega)
            k4 = self.derivative(q + dt * k3, omega)
            q = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return q

    def rotation(self, mu: float) -> np.ndarray:
        c, s = np.cos(mu), np.sin(mu)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def mount_points(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """s_l, s_r in the world [m]."""
        B = self.rotation(q[2])
        base = np.array([q[0], q[1], 0.0])
        return base + B @ self._mounts[0], base + B @ self._mounts[1]

    def measure(self, q: np.ndarray) -> np.ndarray:
        """r (6): both end-effector points in the world, from Pinocchio's numeric kinematics."""
        m = self.m
        B = self.rotation(q[2])
        out = []
        for (model, data, frame), s, theta in zip(self._arms, self.mount_points(q),
                                                  (q[5:5 + m], q[5 + m:5 + 2 * m])):
            pin.framesForwardKinematics(model, data, np.ascontiguousarray(theta))
            out.append(B @ data.oMf[frame].translation + s)
        return np.concatenate(out)

    def arm_points(self, q: np.ndarray) -> list[np.ndarray]:
        """For drawing: each arm's mount, joint origins and end-effector in the world, (k, 3)."""
        m = self.m
        B = self.rotation(q[2])
        chains = []
        for (model, data, frame), s, theta in zip(self._arms, self.mount_points(q),
                                                  (q[5:5 + m], q[5 + m:5 + 2 * m])):
            pin.framesForwardKinematics(model, data, np.ascontiguousarray(theta))
            pts = [np.zeros(3)] + [data.oMi[j].translation for j in range(1, model.njoints)]
            pts.append(data.oMf[frame].translation)
            chains.append(np.array([B @ p + s for p in pts]))
        return chains

    def footprint(self, q: np.ndarray) -> np.ndarray:
        """For drawing: the platform's outline at axle height, (5, 3), closed."""
        pf = self.config.platform
        B = self.rotation(q[2])
        base = np.array([q[0], q[1], 0.0])
        back = -max(pf.x_l, pf.x_r) * 0.6
        corners = [(pf.x_l, pf.y_l), (back, pf.y_l), (back, -pf.y_r), (pf.x_r, -pf.y_r), (pf.x_l, pf.y_l)]
        return np.array([base + B @ np.array([x, y, 0.0]) for x, y in corners])
