"""Published URDFs, unedited (example-robot-data, a test extra): the chain from a base link to a
frame with every other joint locked, continuous joints as one angle each, quarter turns exact.

The chain model is checked against Pinocchio's own model of the whole URDF (with the same
quarter turns), the symbolic kinematics (C++ helper or pinocchio.casadi) against the chain
model, and the snapped model against the URDF as written.
"""

from __future__ import annotations

from pathlib import Path

import casadi
import numpy as np
import pinocchio as pin
import pytest

from pcvcc.model import arm_kinematics as ak
from pcvcc.model.urdf import QUARTER_TURN_TOL, SNAP_TOL, Arm, arm_model, frame_index, inspect_arm, snapped_rpy

# name: (URDF under robots/, frame, base ("" = root), locked values)
ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp", "", {"panda_finger_joint1": 0.02}),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", "", {}),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0", "base_link", {}),
    "baxter-left": ("baxter_description/urdf/baxter.urdf", "left_gripper", "torso", {}),
}
SAMPLES = 40


def _arm(robots: Path, name: str) -> Arm:
    urdf, frame, base, lock = ARMS[name]
    return Arm(robots / urdf, frame, base=base, lock=tuple(sorted(lock.items())))


def _full_fk(full: pin.Model, arm: Arm, theta: np.ndarray) -> pin.SE3:
    """The frame in the base link's frame, by Pinocchio's model of the whole URDF: the chain at
    theta (a continuous joint as (cos, sin)), every other joint at its lock value or 0."""
    info = inspect_arm(arm)
    values = dict(zip(info.joint_names, theta)) | {n: v for n, v in info.locked if v is not None}
    q = pin.neutral(full)
    for j in range(1, full.njoints):
        jm, v = full.joints[j], values.get(full.names[j], 0.0)
        if jm.nq == 2:
            q[jm.idx_q:jm.idx_q + 2] = (np.cos(v), np.sin(v))
        else:
            q[jm.idx_q] = v
    data = full.createData()
    pin.framesForwardKinematics(full, data, q)
    base = data.oMf[full.getFrameId(info.base, pin.FrameType.BODY)]
    return base.inverse() * data.oMf[frame_index(full, arm.frame, arm.frame_type, Path(arm.urdf))]


def _angles(arm: Arm, seed: int) -> np.ndarray:
    info = inspect_arm(arm)
    rng = np.random.default_rng(seed)
    # a continuous joint anywhere in two turns: the controller's angle is not wrapped
    lo = np.where(np.isfinite(info.lower), info.lower, -2 * np.pi)
    hi = np.where(np.isfinite(info.upper), info.upper, 2 * np.pi)
    return rng.uniform(lo, hi, size=(SAMPLES, info.nq))


def test_chains_have_the_expected_joints_and_lock_the_rest(robots):
    panda = inspect_arm(_arm(robots, "panda"))
    assert panda.nq == 7 and panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.locked == (("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.0))
    kinova = inspect_arm(_arm(robots, "kinova"))
    assert kinova.nq == 6 and kinova.continuous == (True, False, False, True, False, True)
    assert np.all(np.isinf(kinova.lower[[0, 3, 5]])) and kinova.lower[1] == pytest.approx(0.820304748437)
    np.testing.assert_allclose(kinova.velocity, [0.628318530718] * 3 + [0.837758040957] * 3, rtol=1e-12)
    baxter = inspect_arm(_arm(robots, "baxter-left"))
    assert baxter.joint_names == ("left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2")
    assert {n for n, _ in baxter.locked} >= {"right_s0", "right_w2", "head_pan"}


@pytest.mark.parametrize("name", ARMS)
def test_chain_model_equals_pinocchios_model_of_the_whole_urdf(robots, name):
    arm = _arm(robots, name)
    chain = arm_model(arm)
    full = pin.buildModelFromXML(snapped_rpy(Path(arm.urdf).read_text()))
    data = chain.model.createData()
    for theta in _angles(arm, seed=len(name)):
        pin.framesForwardKinematics(chain.model, data, theta)
        ref = _full_fk(full, arm, theta)
        np.testing.assert_allclose(data.oMf[chain.frame_id].translation, ref.translation, rtol=0, atol=1e-14)
        np.testing.assert_allclose(data.oMf[chain.frame_id].rotation, ref.rotation, rtol=0, atol=1e-14)


@pytest.mark.parametrize("name", ARMS)
def test_quarter_turns_move_the_tip_less_than_the_snap_bound_from_the_urdf_as_written(robots, name):
    arm = _arm(robots, name)
    chain = arm_model(arm)
    written = pin.buildModelFromUrdf(str(arm.urdf))
    data = chain.model.createData()
    worst = 0.0
    for theta in _angles(arm, seed=7):
        pin.framesForwardKinematics(chain.model, data, theta)
        worst = max(worst, float(np.max(np.abs(data.oMf[chain.frame_id].translation - _full_fk(written, arm, theta)
                                               .translation))))
    # each of at most ~12 placements turned by < QUARTER_TURN_TOL, on an arm under 2 m
    assert worst < 12 * 2 * QUARTER_TURN_TOL


@pytest.mark.parametrize("name", ARMS)
def test_symbolic_kinematics_equal_the_chain_model(robots, name):
    arm = _arm(robots, name)
    chain = arm_model(arm)
    f = ak.arm_fk_function(arm, name="fk")
    theta = casadi.SX.sym("theta", chain.info.nq)
    p, R, J = f(theta)
    check = casadi.Function("check", [theta], [p, R, J, casadi.jacobian(p, theta)])
    data = chain.model.createData()
    for q in _angles(arm, seed=3):
        p_, R_, J_, J_ad = (np.array(v) for v in check(q))
        pin.framesForwardKinematics(chain.model, data, q)
        J_ref = pin.computeFrameJacobian(chain.model, data, q, chain.frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(p_.ravel(), data.oMf[chain.frame_id].translation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(R_, data.oMf[chain.frame_id].rotation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J_, J_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J_ad, J_ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["kinova", "ur5"])
def test_no_placement_entry_of_a_ros_file_is_left_near_0_or_1(robots, name):
    """ROS files write quarter turns with 9 to 11 digits: nothing within 1e-9 of 0 or +-1 survives."""
    model = arm_model(_arm(robots, name)).model
    entries = np.concatenate([np.r_[M.rotation.ravel(), M.translation] for M in
                              [*model.jointPlacements, *(f.placement for f in model.frames)]])
    for v in (0.0, 1.0, -1.0):
        near = np.abs(entries - v)
        assert not np.any((near > 0) & (near < 1e-9)), (v, entries[(near > 0) & (near < 1e-9)])
    assert SNAP_TOL < 1e-9


def test_chain_model_serializes_reproducibly(robots, tmp_path):
    """The C++ helper gets the model as these bytes: the same model every time, read back whole."""
    chain = arm_model(_arm(robots, "kinova"))
    (tmp_path / "arm.bin").write_bytes(chain.binary())
    assert chain.binary() == (tmp_path / "arm.bin").read_bytes()
    loaded = pin.Model()
    loaded.loadFromBinary(str(tmp_path / "arm.bin"))
    assert loaded == chain.model
