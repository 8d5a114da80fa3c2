"""An arm's hand point and its Jacobian in the world frame, written out for the controller's step.

Pinocchio's symbolic kinematics (pcvcc.model.arm_kinematics) compose general rigid motions:
every joint's placement and rotation as full 3x3 products, the hand's orientation and the
Jacobian in the arm's base frame, then rotated into the world. The controller needs less: the
hand point r (Eq. 10) and dr/dtheta (the joint block of K, Eq. 11) in the world frame. Here the
same chain model (pcvcc.model.urdf.arm_model: the same placements, snapped, the same axes) is
walked twice, with (R_j, t_j) joint j's placement and Rot_j its turn about its own axis:

    forward   Z_j = Q_parent R_j,  Q_j = Z_j Rot_j       each joint's frame in the world, from
                                                       Q_0 = B(mu) R_mount; a turn about x, y or
                                                       z mixes two columns (12 products)
    backward  v_last = t_f,  u_j = Rot_j v_j,          the hand seen from joint j, in its turned
              v_parent = t_j + R_j u_j                 frame (p - o_j = Q_j v_j): vectors only
              J_j = a_j x (p - o_j) = Z_j (axis x u_j)   a rotation keeps cross products, and
                                                       axis x u has two entries
    p = o_0 + Q_0 v_0

so that no joint origin and no hand orientation is ever formed. A first joint about the vertical
turns with the heading, Q_1 = Rz(mu +- theta_1) R_mount R_1. Snapped placements are quarter
turns: their 0 and +-1 entries are constants, whose products cost nothing. The values are
Pinocchio's up to rounding (tests/model/test_hand_kinematics.py).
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


def _rodrigues(u: np.ndarray, c: ca.SX, s: ca.SX) -> ca.SX:
    """The rotation by theta about the unit axis u: c I + s [u]x + (1 - c) u u'."""
    cross = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return c * _constant(np.eye(3)) + s * _constant(cross) + (1 - c) * _constant(np.outer(u, u))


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
    path, k = [], frame.parentJoint
    while k > 0:   # the joints from the hand's back to the base (a chain model: all of them)
        path.insert(0, k)
        k = model.parents[k]
    Q = {0: rotation_z(ca.cos(mu), ca.sin(mu)) @ _constant(mount)}
    Z, cs, first = {}, {}, None
    for j in path:   # forward: each joint's frame in the world
        parent, R = model.parents[j], model.jointPlacements[j].rotation
        Z[j] = Q[parent] @ _constant(R)
        vertical = _vertical_sign(mount @ R, model.joints[j]) if parent == 0 else 0
        if vertical:
            # a first joint about the vertical turns with the heading: B(mu) Rot(theta) = Rz(mu +- theta)
            # exactly, one angle's sine and cosine instead of a 3 x 3 product
            angle = mu + vertical * theta[j - 1]
            Q[j], first = rotation_z(ca.cos(angle), ca.sin(angle)) @ _constant(mount @ R), j
        elif j != path[-1]:
            cs[j] = (ca.cos(theta[j - 1]), ca.sin(theta[j - 1]))
            Q[j] = _turned(Z[j], model.joints[j], *cs[j])
    # backward: v_j, the hand from joint j's origin in its turned frame (p - o_j = Q_j v_j), and
    # J_j = a_j x (p - o_j) = Z_j (axis x Rot v_j): rotations keep cross products
    # v = v_e + v_k: the placements' constants v_k are kept apart until a turn mixes their entry,
    # so that an entry carried along joints' axes adds them up as one constant (one operation
    # less per placement it passes); along the axis a turn and the cross products leave it be
    cols = {}
    v_e, v_k = ca.SX(3, 1), np.asarray(frame.placement.translation, dtype=float)
    for j in reversed(path):
        joint, M = model.joints[j], model.jointPlacements[j]
        v_e, v_k = _settled(v_e, v_k, joint)
        if j == first:
            # Q_j formed: J_j = Q_j (axis x v_j) = (Q_j axis) x (Q_j v_j), the hand's offset from
            # the joint in the world (turned once, for the hand point too) crossed with the vertical
            cols[j] = ca.cross(Q[j] @ _constant(_axis_vector(joint)), Q[j] @ v_e)
            break
        if j not in cs:
            cs[j] = (ca.cos(theta[j - 1]), ca.sin(theta[j - 1]))
        u_e = _turned_vector(v_e, joint, *cs[j])
        cols[j] = Z[j] @ ca.cross(_constant(_axis_vector(joint)), u_e)
        v_e, v_k = _constant(M.rotation) @ u_e, np.asarray(M.translation, dtype=float) + M.rotation @ v_k
    if first is not None:
        p = _placed(o0 + Q[0] @ _constant(model.jointPlacements[first].translation), Q[first], v_e, v_k)
    else:
        p = _placed(o0, Q[0], v_e, v_k)
    m = model.njoints - 1
    # joints off the hand's path (none in a chain model) move nothing: their columns stay 0
    return p, ca.horzcat(*[cols.get(j, ca.SX.zeros(3, 1)) for j in range(1, m + 1)])


def _settled(v_e: ca.SX, v_k: np.ndarray, joint) -> tuple[ca.SX, np.ndarray]:
    """(v_e, v_k) with the constants of the entries the joint's turn mixes added in (all of them
    for an axis off x, y, z): what is left in v_k lies along the joint's axis."""
    k = _ALIGNED.get(joint.shortname())
    mixed = [i for i in range(3) if i != k and v_k[i] != 0]
    if not mixed:
        return v_e, v_k
    out = [v_e[i] + v_k[i] if i in mixed else v_e[i] for i in range(3)]
    return ca.vertcat(*out), np.where(np.isin(np.arange(3), mixed), 0.0, v_k)


def _placed(origin: ca.SX, Q: ca.SX, v_e: ca.SX, v_k: np.ndarray) -> ca.SX:
    """origin + Q (v_e + v_k), the constant part Q v_k added to the origin's first when it is
    constant (a vertical entry of v_k: it joins the origin's height as one constant)."""
    shift = Q @ _constant(v_k)
    if ca.SX(shift).is_constant():
        return (origin + shift) + Q @ v_e
    return origin + Q @ (v_e + _constant(v_k))


def _axis_vector(joint) -> np.ndarray:
    """The joint's unit axis in its own frame."""
    k = _ALIGNED.get(joint.shortname())
    return np.eye(3)[k] if k is not None else _unit_axis(joint)


def _turned_vector(v: ca.SX, joint, c: ca.SX, s: ca.SX) -> ca.SX:
    """Rot(theta) v."""
    k = _ALIGNED.get(joint.shortname())
    if k is None:
        return _rodrigues(_unit_axis(joint), c, s) @ v
    a, b = (k + 1) % 3, (k + 2) % 3
    out = [v[0], v[1], v[2]]
    out[a], out[b] = c * v[a] - s * v[b], s * v[a] + c * v[b]
    return ca.vertcat(*out)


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
