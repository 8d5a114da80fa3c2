"""The kinematic plant: its formula (written once, for numpy and for CasADi), and the Python plant.

The plant integrates q' = N(q) omega under a zero-order hold (classic RK4, PLANT_SUBSTEPS steps
per period). `hold_step` is the formula; the Python plant evaluates it on numpy arrays and
codegen on SX symbols (the generated plant step), so the two agree to rounding of libm's cos and
sin. The Python plant measures r with Pinocchio's numeric kinematics, not the symbolic model, so
that each checks the other; both evaluate the same chain model (pcvcc.model.urdf.arm_model:
joints off the chain locked, continuous joints revolute, placements snapped), placed on the
platform by the mount offsets and each arm's mount_rpy.
"""

from __future__ import annotations

from types import SimpleNamespace

import casadi as ca
import numpy as np
import pinocchio as pin

from pcvcc.config.schema import Config
from pcvcc.model.platform import Platform, mount_rotation
from pcvcc.model.urdf import arm_model

PLANT_SUBSTEPS = 4  # RK4 steps per control period

# The array operations `hold_step` needs, for each kind of array it runs on.
NUMPY = SimpleNamespace(cos=np.cos, sin=np.sin,
                        stack=lambda x, y, mu, rest: np.concatenate([[x, y, mu], rest]))
CASADI = SimpleNamespace(cos=ca.cos, sin=ca.sin, stack=ca.vertcat)


def derivative(q, omega, pf: Platform, ops=NUMPY):
    """q' = N(q) omega: nonholonomic platform (Eqs. 1-3, the notes' r_w / (2a)), wheels and joints
    integrate their rates."""
    v = pf.r_w / 2.0 * (omega[0] + omega[1])
    return ops.stack(v * ops.cos(q[2]), v * ops.sin(q[2]), pf.r_w / (2.0 * pf.a) * (omega[1] - omega[0]),
                     omega)


def hold_step(q, omega, h: float, pf: Platform, ops=NUMPY, substeps: int = PLANT_SUBSTEPS):
    """q after holding omega for h seconds (classic RK4, `substeps` steps of h / substeps)."""
    dt = h / substeps
    for _ in range(substeps):
        k1 = derivative(q, omega, pf, ops)
        k2 = derivative(q + dt / 2 * k1, omega, pf, ops)
        k3 = derivative(q + dt / 2 * k2, omega, pf, ops)
        k4 = derivative(q + dt * k3, omega, pf, ops)
        q = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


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
        pf = config.platform
        self._mounts = (np.array([pf.x_l, pf.y_l, pf.z_m]), np.array([pf.x_r, -pf.y_r, pf.z_m]))
        self._rotations = tuple(mount_rotation(arm.mount_rpy) for arm in (config.left, config.right))
        self._arms = []
        for arm in (config.left, config.right):
            chain = arm_model(arm)
            self._arms.append((chain.model, chain.model.createData(), chain.frame_id))

    def advance(self, q: np.ndarray, omega: np.ndarray, h: float) -> np.ndarray:
        """q after holding omega for h seconds."""
        return hold_step(q, omega, h, self.config.platform, NUMPY, self.substeps)

    def advance_held(self, q: np.ndarray, omega: np.ndarray, h: float, periods: int) -> np.ndarray:
        """q after holding omega for `periods` control periods, integrated period by period (the
        same RK4 steps as `periods` one-period holds)."""
        for _ in range(periods):
            q = self.advance(q, omega, h)
        return q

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
