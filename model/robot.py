"""The double-arm mobile robot, symbolic: r (Eq. 10), K (Eq. 11), s_l and C (Eq. 8), N.

Configuration q = (x_sp, y_sp, mu, phi_l, phi_r, theta_l, theta_r), 5 + 2m entries; controlled
velocities omega = (phi_l', phi_r', theta_l', theta_r'), 2 + 2m entries. The platform is
nonholonomic, so q' = N(q) omega, and K is built exactly as dr/dq N(q) rather than from the
paper's closed form (whose D row has a typo, see the notes); tests compare the two.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.errors import ModelError
from pcvcc.model import platform as plat
from pcvcc.model.arm_kinematics import arm_fk_function
from pcvcc.model.platform import Platform
from pcvcc.model.urdf import Arm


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


def symbolic_kinematics(q: ca.SX, pf: Platform, fk_left: ca.Function, fk_right: ca.Function,
                        mount_l: np.ndarray | None = None, mount_r: np.ndarray | None = None):
    """r, K, s_l, C and N as SX expressions of the configuration symbol q.

    Args:
        q: the configuration symbol (5 + 2m).
        pf: the platform.
        fk_left, fk_right: each arm's kinematics in its base frame.
        mount_l, mount_r: each base frame's orientation in the platform frame (3 x 3; default
            the identity).
    """
    m = fk_left.size1_in(0)
    mu = q[2]
    theta_l, theta_r = q[5:5 + m], q[5 + m:5 + 2 * m]
    B = plat.rotation(mu)
    off_l, off_r = plat.mount_offsets(pf)
    base = ca.vertcat(q[0], q[1], 0)
    s_l = base + B @ off_l
    s_r = base + B @ off_r
    # the mounts as sparse constants: exact zeros drop out, an identity mount costs nothing
    Rm_l, Rm_r = (ca.sparsify(ca.DM(np.eye(3) if M is None else M)) for M in (mount_l, mount_r))
    p_l, _, J_l = fk_left(theta_l)
    p_r, _, J_r = fk_right(theta_r)
    p_l, J_l, p_r, J_r = Rm_l @ p_l, Rm_l @ J_l, Rm_r @ p_r, Rm_r @ J_r   # base frames -> platform frame
    r = ca.vertcat(B @ p_l + s_l, B @ p_r + s_r)  # Eq. 10

    D2 = plat.base_rates(pf)  # [v; mu'] per wheel rate
    v_row, mu_row = D2[0, :], D2[1, :]
    N = ca.SX.zeros(5 + 2 * m, 2 + 2 * m)
    N[0, 0:2] = ca.cos(mu) * v_row
    N[1, 0:2] = ca.sin(mu) * v_row
    N[2, 0:2] = mu_row
    N[3:, :] = ca.SX.eye(2 + 2 * m)
    # Eq. 11, exactly: the platform block differentiates r in (x_sp, y_sp, mu) only (cheap: the
    # arm positions do not depend on them); the joint block is the arms' geometric Jacobians
    # rotated into the world, which costs far less than differentiating the forward kinematics.
    K_platform = ca.jacobian(r, q[0:3]) @ N[0:3, 0:2]
    zeros = ca.SX.zeros(3, m)
    K = ca.horzcat(K_platform, ca.vertcat(ca.horzcat(B @ J_l, zeros), ca.horzcat(zeros, B @ J_r)))
    C = (ca.jacobian(s_l, q[0:3]) @ N[0:3, 0:2])[0:2, :]   # Eq. 8, rows x and y of s_l
    return r, K, s_l, C, N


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
    r, K, s_l, C, N = symbolic_kinematics(q, platform, fk_left, fk_right, plat.mount_rotation(left.mount_rpy),
                                          plat.mount_rotation(right.mount_rpy))
    fn = lambda name, outs, names: ca.Function(name, [q], outs, ["q"], names)  # noqa: E731
    return RobotModel(
        m=m, platform=platform, fk_left=fk_left, fk_right=fk_right,
        r=fn("r", [r], ["r"]), K=fn("K", [K], ["K"]), s_l=fn("s_l", [s_l], ["s_l"]),
        C=fn("C", [C], ["C"]), N=fn("N", [N], ["N"]),
        kinematics=fn("kinematics", [r, K, s_l, C], ["r", "K", "s_l", "C"]))
