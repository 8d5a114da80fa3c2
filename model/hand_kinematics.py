"""An arm's hand point and its Jacobian in the world frame, written out for the controller's step.

Pinocchio's symbolic kinematics (pcvcc.model.arm_kinematics) compose general rigid motions:
every joint's placement and rotation as full 3x3 products, the hand's orientation and the
Jacobian in the arm's base frame, then rotated into the world. The controller needs less: the
hand point r (Eq. 10) and dr/dtheta (the joint block of K, Eq. 11) in the world frame. Here the
same chain model (pcvcc.model.urdf.arm_model: the same placements, snapped, the same axes) is
walked once from the world:

    o_j = o_parent + Q_parent t_j             joint j's origin (t_j its placement's translation)
    Z_j = Q_parent R_j                        its frame before it turns (R_j: placement rotation)
    Q_j = Z_j Rot_axis(theta_j)               about its own x, y or z: two columns mixed, 12 products
    p   = o_m + Z_m (Rot_axis(theta_m) t_f)   the hand point (t_f the frame's placement)
    J_j = a_j x (p - o_j)                     a_j = Z_j axis: a revolute joint's geometric Jacobian

starting from the mount's orientation and point in the world (Q_0 = B(mu) R_mount, o_0 = s_l).
Snapped placements are quarter turns: their 0 and +-1 entries are constants, so their products
cost nothing; the hand's orientation is never formed (the last rotation acts on one vector).
The values are Pinocchio's up to rounding (tests/model/test_hand_kinematics.py).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pcvcc.model.urdf import ArmModel

# a joint's axis by Pinocchio's shortname: the index of its own frame's axis
_ALIGNED = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


def _constant(values: np.ndarray) -> ca.DM:
    """A placement's entries as a sparse constant: its exact zeros drop out of every product."""
    return ca.sparsify(ca.DM(np.asarray(values, dtype=float)))


def _unit_axis(joint) -> np.ndarray | None:
    """The joint's axis in its own frame when it is not one of x, y, z (RevoluteUnaligned)."""
    return None if joint.shortname() in _ALIGNED else np.asarray(joint.extract().axis, dtype=float).ravel()


def _turned(Z: ca.SX, joint, c: ca.SX, s: ca.SX) -> ca.SX:
    """Z Rot(theta): the frame after the joint turned by theta (c, s its cosine and sine)."""
    k = _ALIGNED.get(joint.shortname())
    if k is None:
        return Z @ _rodrigues(_unit_axis(joint), c, s)
    a, b = (k + 1) % 3, (k + 2) % 3
    cols = [Z[:, 0], Z[:, 1], Z[:, 2]]
    cols[a], cols[b] = c * Z[:, a] + s * Z[:, b], c * Z[:, b] - s * Z[:, a]
    return ca.horzcat(*cols)


def _turned_vector(v: np.ndarray, joint, c: ca.SX, s: ca.SX) -> ca.SX:
    """Rot(theta) v for a constant vector v."""
    k = _ALIGNED.get(joint.shortname())
    if k is None:
        return _rodrigues(_unit_axis(joint), c, s) @ _constant(v)
    a, b = (k + 1) % 3, (k + 2) % 3
    out = [ca.SX(float(x)) for x in v]
    out[a], out[b] = c * v[a] - s * v[b], s * v[a] + c * v[b]
    return ca.vertcat(*out)


def _rodrigues(u: np.ndarray, c: ca.SX, s: ca.SX) -> ca.SX:
    """The rotation by theta about the unit axis u: c I + s [u]x + (1 - c) u u'."""
    cross = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return c * _constant(np.eye(3)) + s * _constant(cross) + (1 - c) * _constant(np.outer(u, u))


def _axis(Z: ca.SX, joint) -> ca.SX:
    """The joint's axis in the world: a column of Z, or Z u."""
    k = _ALIGNED.get(joint.shortname())
    return Z[:, k] if k is not None else Z @ _constant(_unit_axis(joint))


def hand_point(chain: ArmModel, theta: ca.SX, mu: ca.SX, mount: np.ndarray, o0: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The hand point p (3) and dp/dtheta (3 x m) in the world.

    Args:
        chain: the arm's chain model (joints 1..m, each revolute about x, y, z or an axis).
        theta: the joint angles (m) [rad].
        mu: the platform's heading [rad]: the base frame's orientation in the world is B(mu) mount.
        mount: the base frame's orientation in the platform frame (3 x 3, constant).
        o0: the base frame's origin in the world (3) [m].
    """
    model = chain.model
    frame = model.frames[chain.frame_id]
    m = model.njoints - 1
    Q = {0: rotation_z(ca.cos(mu), ca.sin(mu)) @ _constant(mount)}
    o = {0: o0}
    Z, cs = {}, {}
    for j in range(1, m + 1):
        parent, M = model.parents[j], model.jointPlacements[j]
        o[j] = o[parent] + Q[parent] @ _constant(M.translation)
        Z[j] = Q[parent] @ _constant(M.rotation)
        cs[j] = (ca.cos(theta[j - 1]), ca.sin(theta[j - 1]))
        if any(model.parents[k] == j for k in range(j + 1, m + 1)):   # only a joint with a child needs Q_j
            Q[j] = _turned(Z[j], model.joints[j], *cs[j])
            vertical = _vertical_sign(mount @ M.rotation, model.joints[j]) if parent == 0 else 0
            if vertical:
                # a first joint about the vertical turns with the heading: B(mu) Rot(theta) = Rz(mu +- theta)
                # exactly, one angle's sine and cosine instead of a 3 x 3 product
                angle = mu + vertical * theta[j - 1]
                Q[j] = rotation_z(ca.cos(angle), ca.sin(angle)) @ _constant(mount @ M.rotation)
    last = frame.parentJoint
    f = frame.placement
    p = o[last] + Z[last] @ _turned_vector(f.translation, model.joints[last], *cs[last])
    # joints off the hand's path (none in a chain model) move nothing: their columns stay 0
    on_path, k = set(), last
    while k > 0:
        on_path.add(k)
        k = model.parents[k]
    cols = [ca.cross(_axis(Z[j], model.joints[j]), p - o[j]) if j in on_path else ca.SX.zeros(3, 1)
            for j in range(1, m + 1)]
    return p, ca.horzcat(*cols)


def rotation_z(c: ca.SX, s: ca.SX) -> ca.SX:
    """The rotation about the vertical by the angle of cosine c and sine s (B of Eq. 6)."""
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _vertical_sign(M: np.ndarray, joint) -> int:
    """+1 or -1 when the joint's axis, seen through the constant rotation M, is exactly +-e_z, else 0."""
    k = _ALIGNED.get(joint.shortname())
    if k is None:
        return 0
    axis = M[:, k]
    for sign in (1, -1):
        if np.array_equal(axis, [0.0, 0.0, float(sign)]):
            return sign
    return 0
