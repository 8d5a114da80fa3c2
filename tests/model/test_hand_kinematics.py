"""The controller's hand kinematics (pcvcc.model.hand_kinematics) against Pinocchio's numeric
model of the same chain: the hand point and its Jacobian in the world, for the shipped arms and
published ones (aligned and unaligned axes), on mounts that keep the first joint vertical (the
heading folded into its angle) and mounts that do not."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from pcvcc.config import load_config
from pcvcc.model.hand_kinematics import hand_point
from pcvcc.model.urdf import Arm, arm_model
from pcvcc.model import URDF_DIR
from pcvcc.model.platform import mount_rotation

PUBLISHED = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", "", {"panda_finger_joint1": 0.02}),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", "", {}),
    "baxter-left": ("baxter_description/urdf/baxter.urdf", "left_gripper", "torso", {}),
}
# upright, upside down and yawed (first joint still vertical, turned the other way), pitched (not vertical)
MOUNTS = [(0.0, 0.0, 0.0), (np.pi, 0.0, 0.4), (0.0, -0.3, 0.0)]


def _reference(chain, theta, mu, mount, o0):
    """Pinocchio's frame point and LOCAL_WORLD_ALIGNED Jacobian, placed in the world."""
    data = chain.model.createData()
    pin.computeJointJacobians(chain.model, data, theta)
    pin.updateFramePlacements(chain.model, data)
    c, s = np.cos(mu), np.sin(mu)
    Q0 = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ mount
    J = pin.getFrameJacobian(chain.model, data, chain.frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
    return Q0 @ data.oMf[chain.frame_id].translation + o0, Q0 @ J


def _check(chain, mount, seed):
    m = chain.model.nq
    theta, mu, o0 = ca.SX.sym("theta", m), ca.SX.sym("mu"), ca.SX.sym("o0", 3)
    f = ca.Function("f", [theta, mu, o0], list(hand_point(chain, theta, mu, mount, o0)))
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(chain.info.lower), chain.info.lower, -2 * np.pi)
    hi = np.where(np.isfinite(chain.info.upper), chain.info.upper, 2 * np.pi)
    for _ in range(30):
        q, h, o = rng.uniform(lo, hi), rng.uniform(-4, 4), rng.uniform(-2, 2, 3)
        p, J = (np.asarray(v) for v in f(q, h, o))
        p_ref, J_ref = _reference(chain, q, h, mount, o)
        np.testing.assert_allclose(p.ravel(), p_ref, rtol=0, atol=1e-13)
        np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize("rpy", MOUNTS)
def test_the_shipped_arms_equal_pinocchio_in_the_world(rpy):
    config = load_config()
    for k, arm in enumerate((config.left, config.right, Arm(URDF_DIR / "ur5.urdf", "tool0"))):
        _check(arm_model(arm), mount_rotation(rpy), seed=k)


@pytest.mark.parametrize("name", PUBLISHED)
def test_published_arms_equal_pinocchio_in_the_world(robots, name):
    urdf, frame, base, lock = PUBLISHED[name]
    chain = arm_model(Arm(robots / urdf, frame, base=base, lock=tuple(sorted(lock.items()))))
    for k, rpy in enumerate(MOUNTS):
        _check(chain, mount_rotation(rpy), seed=10 + k)


_AXES = ["1 0 0", "0 1 0", "0 0 -1", "0.6 0 0.8", "0 0 1"]


def _axes_urdf(folder) -> Arm:
    """A five-joint arm with an axis about x, y, -z, an unaligned one and z, placements turned."""
    links = "".join(f'<link name="l{k}"/>' for k in range(len(_AXES) + 2))
    joints = "".join(
        f'<joint name="j{k}" type="revolute"><parent link="l{k}"/><child link="l{k + 1}"/>'
        f'<origin xyz="0.1 {0.05 * k} 0.2" rpy="{0.3 * k} -0.2 {1.5707963267948966 * (k % 2)}"/>'
        f'<axis xyz="{axis}"/><limit lower="-3" upper="3" velocity="2" effort="1"/></joint>'
        for k, axis in enumerate(_AXES))
    n = len(_AXES)
    hand = (f'<joint name="hand_joint" type="fixed"><parent link="l{n}"/><child link="l{n + 1}"/>'
            '<origin xyz="0.03 -0.02 0.12" rpy="0 0 0"/></joint>')
    path = folder / "axes.urdf"
    path.write_text(f'<robot name="axes">{links}{joints}{hand}</robot>')
    return Arm(path, f"l{n + 1}")


def test_x_y_and_unaligned_axes_equal_pinocchio(tmp_path):
    chain = arm_model(_axes_urdf(tmp_path))
    kinds = {chain.model.joints[j].shortname() for j in range(1, chain.model.njoints)}
    assert {"JointModelRX", "JointModelRY", "JointModelRZ"} < kinds and len(kinds) == 4   # + RevoluteUnaligned
    for k, rpy in enumerate(MOUNTS):
        _check(chain, mount_rotation(rpy), seed=20 + k)


def test_a_vertical_first_joint_costs_one_sine_and_cosine_of_the_summed_angle():
    """The Sawyer's first joint is vertical: its frame is Rz(mu + theta_1), and neither the
    heading's own sine nor the joint's appears in the hand point."""
    chain = arm_model(load_config().left)
    theta, mu, o0 = ca.SX.sym("theta", 6), ca.SX.sym("mu"), ca.SX.sym("o0", 3)
    p, _ = hand_point(chain, theta, mu, np.eye(3), o0)
    text = str(p)
    assert "=(mu+theta_0)" in text and "sin(theta_0)" not in text and "sin(mu)" not in text
