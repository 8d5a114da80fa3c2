"""Tests of pcvcc.model.urdf: which URDFs make a usable arm, and the errors that name what is wrong."""

from __future__ import annotations


import numpy as np
import pinocchio as pin
import pytest

from pcvcc.errors import ModelError
from pcvcc.model import URDF_DIR
from pcvcc.model.urdf import inspect_arm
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


def test_inspect_arm_reads_joint_names_and_limits_from_urdf():
    info = inspect_arm(SAWYER, "hand")
    model = pin.buildModelFromUrdf(str(SAWYER))
    assert info.nq == 6
    assert info.joint_names == tuple(model.names[1:])
    np.testing.assert_array_equal(info.lower, model.lowerPositionLimit)
    np.testing.assert_array_equal(info.upper, model.upperPositionLimit)
    np.testing.assert_array_equal(info.velocity, model.velocityLimit)
    assert np.all(info.lower < info.upper) and np.all(info.velocity > 0)


def test_missing_urdf_raises_model_error_naming_the_path(tmp_path):
    missing = tmp_path / "no_such_arm.urdf"
    with pytest.raises(ModelError, match="no_such_arm.urdf"):
        inspect_arm(missing, "hand")
    with pytest.raises(ModelError, match="not found"):
        ak.arm_fk_function(missing, "hand")


def test_unknown_frame_raises_model_error_naming_it_and_listing_frames():
    with pytest.raises(ModelError, match="'gripper'") as err:
        ak.arm_fk_function(SAWYER, "gripper")
    assert "hand" in str(err.value) and "l3" in str(err.value)


def test_unparsable_urdf_raises_model_error(tmp_path):
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="cannot parse"):
        inspect_arm(bad, "a")


def test_prismatic_joint_raises_model_error_naming_joint_and_type(tmp_path):
    urdf = tmp_path / "slider.urdf"
    urdf.write_text(_urdf([("j1", "revolute", "base", "a"), ("slide", "prismatic", "a", "tip")]))
    with pytest.raises(ModelError, match="'slide'.*prismatic"):
        inspect_arm(urdf, "tip")


def test_continuous_joint_raises_model_error_saying_it_is_unsupported(tmp_path):
    urdf = tmp_path / "wheel.urdf"
    urdf.write_text(_urdf([("spin", "continuous", "base", "tip")]))
    with pytest.raises(ModelError, match="'spin'.*continuous"):
        inspect_arm(urdf, "tip")


def test_branching_model_raises_model_error_naming_the_branch(tmp_path):
    urdf = tmp_path / "two_fingers.urdf"
    urdf.write_text(
        _urdf([("j1", "revolute", "base", "a"), ("left", "revolute", "a", "l"), ("right", "revolute", "a", "r")])
    )
    with pytest.raises(ModelError, match="not a serial chain.*left, right.*'j1'"):
        inspect_arm(urdf, "l")


def test_frame_before_the_last_joint_raises_model_error(tmp_path):
    urdf = tmp_path / "short.urdf"
    urdf.write_text(_urdf([("j1", "revolute", "base", "a"), ("j2", "revolute", "a", "tip")]))
    with pytest.raises(ModelError, match="'a' does not end the chain.*j2"):
        inspect_arm(urdf, "a")


def test_fixed_side_branch_is_accepted(tmp_path):
    urdf = tmp_path / "with_sensor.urdf"
    urdf.write_text(
        _urdf([("j1", "revolute", "base", "a"), ("cam", "fixed", "a", "camera"), ("j2", "revolute", "a", "tip")])
    )
    info = inspect_arm(urdf, "tip")
    assert info.joint_names == ("j1", "j2")


