"""The double-arm mobile robot, symbolic: r (Eq. 10), K (Eq. 11), s_l and C (Eq. 8), N.

Configuration q = (x_sp, y_sp, mu, phi_l, phi_r, theta_l, theta_r), 5 + 2m entries; controlled
velocities omega = (phi_l', phi_r', theta_l', theta_r'), 2 + 2m entries. The platform is
nonholonomic, so q' = N(q) omega, and K is built exactly as dr/dq N(q) rather than from the
paper's closed form (whose D row has a typo, see the notes); tests compare the two. The hands
and their joint Jacobians are walked through each arm's chain in the world frame
(pcvcc.model.hand_kinematics); Pinocchio's symbolic kinematics (fk_left, fk_right) are the
reference they are tested against.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.errors import ModelError
from pcvcc.model import platform as plat
from pcvcc.model.arm_kinematics import arm_fk_function
from pcvcc.model.hand_kinematics import hand_point
from pcvcc.model.platform import Platform
from pcvcc.model.urdf import Arm, ArmModel, arm_model


@dataclass(frozen=True)
class RobotModel:
    """Symbolic kinematics of one configured robot; every member is a named casadi.Function."""

    m: int
    platform: Platform     # the platform's geometry the kinematics are built for
    fk_left: ca.Function   # theta (m) -> p (3), R (3x3), J (3 x m): in the arm's base frame
    fk_right: ca.Function
    r: ca.Function         # q -> r (6): both end-effector points in the world, Eq. 10
    K: ca.Function         # q -> K (6 x 2+2m), Eq. 11
    s_l: ca.Function       # q -> s_l (3): the left mount point in the world
    C: ca.Function         # q -> C (2 x 2): x, y rows of s_l' per wheel rate, Eq. 8
    N: ca.Function         # q -> N (5+2m x 2+2m): q' = N omega
    kinematics: ca.Function  # q -> r, K, s_l, C together (one graph, shared subexpressions)

    @property
    def nq(self) -> int:
        return 5 + 2 * self.m

    @property
    def n_omega(self) -> int:
        return 2 + 2 * self.m


def symbolic_kinematics(q: ca.SX, pf: Platform, chain_l: ArmModel, chain_r: ArmModel,
                        mount_l: np.ndarray | None = None, mount_r: np.ndarray | None = None):
    """r, K, s_l, C and N as SX expressions of the configuration symbol q.

    Args:
        q: the configuration symbol (5 + 2m).
        pf: the platform.
        chain_l, chain_r: each arm's chain model (pcvcc.model.urdf.arm_model).
        mount_l, mount_r: each base frame's orientation in the platform frame (3 x 3; default
            the identity).
    """
    m = chain_l.model.nq
    mu = q[2]
    theta_l, theta_r = q[5:5 + m], q[5 + m:5 + 2 * m]
    B = plat.rotation(mu)
    off_l, off_r = plat.mount_offsets(pf)
    base = ca.vertcat(q[0], q[1], 0)
    s_l = base + B @ off_l
    s_r = base + B @ off_r
    # each hand and its joint Jacobian walked from the mount in the world (pcvcc.model.hand_kinematics)
    p_l, J_l = hand_point(chain_l, theta_l, mu, np.eye(3) if mount_l is None else mount_l, s_l)
    p_r, J_r = hand_point(chain_r, theta_r, mu, np.eye(3) if mount_r is None else mount_r, s_r)
    r = ca.vertcat(p_l, p_r)  # Eq. 10

    D2 = plat.base_rates(pf)  # [v; mu'] per wheel rate
    v_row, mu_row = D2[0, :], D2[1, :]
    N = ca.SX.zeros(5 + 2 * m, 2 + 2 * m)
    N[0, 0:2] = ca.cos(mu) * v_row
    N[1, 0:2] = ca.sin(mu) * v_row
    N[2, 0:2] = mu_row
    N[3:, :] = ca.SX.eye(2 + 2 * m)
    # Eq. 11, exactly: r moves with (x_sp, y_sp) one for one and turns with mu about the vertical
    # through the axle midpoint (the arms' points do not depend on them), dr/dmu = e_z x (r - base);
    # the joint block is the arms' geometric Jacobians in the world
    ahead = (ca.cos(mu), ca.sin(mu))
    no_z = ca.SX(1, 2)   # a hand's height does not move with the wheels
    K_platform = ca.vertcat(_platform_columns(ahead, p_l - base, D2), no_z,
                            _platform_columns(ahead, p_r - base, D2), no_z)
    zeros = ca.SX(3, m)   # structural zeros: a hand does not move with the other arm's joints
    K = ca.horzcat(K_platform, ca.vertcat(ca.horzcat(J_l, zeros), ca.horzcat(zeros, J_r)))
    # Eq. 8, rows x and y of s_l, whose offset from the axle midpoint is B off_l
    C = _platform_columns(ahead, B[0:2, :] @ off_l, D2)
    return r, K, s_l, C, N


def _platform_columns(ahead: tuple, d: ca.SX, D2: ca.DM) -> ca.SX:
    """The x, y rows of a point's world velocity per wheel rate (2 x 2), the point at d from the
    axle midpoint: dr/d(x_sp, y_sp, mu) N, column k = v_k (cos mu, sin mu) + mu'_k e_z x d, with
    D2 = [v; mu'] per wheel rate. The wheels turn the platform at opposite rates (mu'_0 = -mu'_1,
    pcvcc.model.platform.base_rates), so the products of d with mu'_1 serve both columns (x (-c)
    is -(x c) exactly): the same numbers as the product with N, half the products."""
    c, s = ahead
    v, turn = [float(x) for x in D2[0, :].full().ravel()], [float(x) for x in D2[1, :].full().ravel()]
    if turn[0] == -turn[1]:
        a, b = d[1] * turn[1], d[0] * turn[1]
        return ca.vertcat(ca.horzcat(v[0] * c + a, v[1] * c - a), ca.horzcat(v[0] * s - b, v[1] * s + b))
    cols = [ca.vertcat(v[k] * c - d[1] * turn[k], v[k] * s + d[0] * turn[k]) for k in range(2)]
    return ca.horzcat(*cols)


def build_robot(name: str, platform: Platform, left: Arm, right: Arm) -> RobotModel:
    """Build the symbolic model of a robot from its arms' URDFs (Pinocchio).

    Args:
        name: the robot's (config's) name, the prefix of its arms' Function names.
        platform: the platform's geometry.
        left, right: the arms (their mount_rpy places each base frame on the platform).
    """
    fk_left = arm_fk_function(left, name=f"{name}_fk_left")
    fk_right = arm_fk_function(right, name=f"{name}_fk_right")
    m = fk_left.size1_in(0)
    if fk_right.size1_in(0) != m:
        raise ModelError(f"the arms have {m} and {fk_right.size1_in(0)} joints; they must have the same number")
    q = ca.SX.sym("q", 5 + 2 * m)
    r, K, s_l, C, N = symbolic_kinematics(q, platform, arm_model(left), arm_model(right),
                                          plat.mount_rotation(left.mount_rpy), plat.mount_rotation(right.mount_rpy))
    fn = lambda name, outs, names: ca.Function(name, [q], outs, ["q"], names)  # noqa: E731
    return RobotModel(
        m=m, platform=platform, fk_left=fk_left, fk_right=fk_right,
        r=fn("r", [r], ["r"]), K=fn("K", [K], ["K"]), s_l=fn("s_l", [s_l], ["s_l"]),
        C=fn("C", [C], ["C"]), N=fn("N", [N], ["N"]),
        kinematics=fn("kinematics", [r, K, s_l, C], ["r", "K", "s_l", "C"]))
