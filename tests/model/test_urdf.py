"""Tests of pcvcc.model.urdf: which URDFs make a usable arm (the chain from a base link to a frame,
every other joint locked), and the errors that name what is wrong."""

from __future__ import annotations


import numpy as np
import pinocchio as pin
import pytest

from pcvcc.errors import ModelError
from pcvcc.model import URDF_DIR
from pcvcc.model.urdf import Arm, inspect_arm
from pcvcc.model import arm_kinematics as ak

SAWYER = URDF_DIR / "sawyer6.urdf"
_INERT = '<inertial><mass value="1e-3"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>'


def _urdf(joints: list[tuple[str, str, str, str]]) -> str:
    """A tiny URDF text from (name, type, parent, child) joints, each offset 0.1 m along z."""
    links = {"base"} | {c for *_, c in joints} | {p for _, _, p, _ in joints}
    text = ['<?xml version="1.0"?>', '<robot name="t">']
    text += [f'<link name="{l}">{_INERT}</link>' for l in sorted(links)]
    for name, kind, parent, child in joints:
        limit = '<limit lower="-1" upper="1" velocity="1" effort="1"/>' if kind in ("revolute", "prismatic") else ""
        text.append(
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>{limit}</joint>'
        )
    return "\n".join(text + ["</robot>"])


def _arm(tmp_path, joints, frame: str, **kw) -> Arm:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_urdf(joints))
    return Arm(urdf, frame, **kw)


def test_inspect_arm_reads_joint_names_and_limits_from_urdf():
    info = inspect_arm(Arm(SAWYER, "hand"))
    model = pin.buildModelFromUrdf(str(SAWYER))
    assert info.nq == 6 and info.base == "base" and info.locked == ()
    assert info.joint_names == tuple(model.names[1:])
    np.testing.assert_array_equal(info.lower, model.lowerPositionLimit)
    np.testing.assert_array_equal(info.upper, model.upperPositionLimit)
    np.testing.assert_array_equal(info.velocity, model.velocityLimit)
    assert np.all(info.lower < info.upper) and np.all(info.velocity > 0) and not any(info.continuous)


def test_missing_urdf_raises_model_error_naming_the_path(tmp_path):
    missing = tmp_path / "no_such_arm.urdf"
    with pytest.raises(ModelError, match="no_such_arm.urdf"):
        inspect_arm(Arm(missing, "hand"))
    with pytest.raises(ModelError, match="not found"):
        ak.arm_fk_function(Arm(missing, "hand"))


def test_unknown_frame_raises_model_error_naming_it_and_listing_frames():
    with pytest.raises(ModelError, match="'gripper'") as err:
        ak.arm_fk_function(Arm(SAWYER, "gripper"))
    assert "hand" in str(err.value) and "l3" in str(err.value)


def test_unparsable_urdf_raises_model_error(tmp_path):
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="cannot parse"):
        inspect_arm(Arm(bad, "a"))


def test_prismatic_joint_on_the_chain_raises_model_error_naming_joint_and_type(tmp_path):
    arm = _arm(tmp_path, [("j1", "revolute", "base", "a"), ("slide", "prismatic", "a", "tip")], "tip")
    with pytest.raises(ModelError, match="'slide'.*prismatic.*chain from 'base' to 'tip'"):
        inspect_arm(arm)


def test_continuous_joint_is_a_revolute_joint_without_position_limits(tmp_path):
    info = inspect_arm(_arm(tmp_path, [("spin", "continuous", "base", "tip")], "tip"))
    assert info.nq == 1 and info.joint_names == ("spin",) and info.continuous == (True,)
    assert info.lower[0] == -np.inf and info.upper[0] == np.inf


def test_joints_off_the_chain_are_locked_at_zero(tmp_path):
    # two fingers on j1: the chain to "l" is j1, left; "right" is locked
    arm = _arm(tmp_path, [("j1", "revolute", "base", "a"), ("left", "revolute", "a", "l"),
                          ("right", "revolute", "a", "r")], "l")
    info = inspect_arm(arm)
    assert info.joint_names == ("j1", "left") and info.locked == (("right", 0.0),)


def test_a_frame_before_the_last_joint_locks_the_joints_after_it(tmp_path):
    info = inspect_arm(_arm(tmp_path, [("j1", "revolute", "base", "a"), ("j2", "revolute", "a", "tip")], "a"))
    assert info.joint_names == ("j1",) and info.locked == (("j2", 0.0),)


def test_lock_values_are_checked_against_the_joint_and_its_limits(tmp_path):
    joints = [("j1", "revolute", "base", "a"), ("j2", "revolute", "a", "tip"), ("finger", "prismatic", "a", "f")]
    assert inspect_arm(_arm(tmp_path, joints, "tip", lock=(("finger", 0.5),))).locked == (("finger", 0.5),)
    with pytest.raises(ModelError, match=r"'finger' = 2 is outside its range \[-1, 1\]"):
        inspect_arm(_arm(tmp_path, joints, "tip", lock=(("finger", 2.0),)))
    with pytest.raises(ModelError, match="'j2' is on the arm's chain.*allowed: finger"):
        inspect_arm(_arm(tmp_path, joints, "tip", lock=(("j2", 0.1),)))
    with pytest.raises(ModelError, match="'thumb' is not in"):
        inspect_arm(_arm(tmp_path, joints, "tip", lock=(("thumb", 0.1),)))


def test_base_link_starts_the_chain_and_must_lie_above_the_frame(tmp_path):
    joints = [("j1", "revolute", "base", "a"), ("j2", "revolute", "a", "b"), ("j3", "revolute", "b", "tip")]
    info = inspect_arm(_arm(tmp_path, joints, "tip", base="a"))
    assert info.joint_names == ("j2", "j3") and info.base == "a" and info.locked == (("j1", 0.0),)
    with pytest.raises(ModelError, match="'a' does not hang below base link 'tip'"):
        inspect_arm(_arm(tmp_path, joints, "a", base="tip"))
    with pytest.raises(ModelError, match="base link 'torso' is not a link.*allowed: base, a, b, tip"):
        inspect_arm(_arm(tmp_path, joints, "tip", base="torso"))


def test_fixed_side_branch_is_accepted(tmp_path):
    arm = _arm(tmp_path, [("j1", "revolute", "base", "a"), ("cam", "fixed", "a", "camera"),
                          ("j2", "revolute", "a", "tip")], "tip")
    info = inspect_arm(arm)
    assert info.joint_names == ("j1", "j2") and info.locked == ()


