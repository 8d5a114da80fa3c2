"""An arm's URDF, read and checked: its joints, their limits, and the frame that ends the chain.

Pinocchio parses the file (numeric model); this module decides whether the controller can use
it and reports, naming the joint or frame, why not. Angles are in rad, velocities in rad/s.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pcvcc.errors import ModelError

# Pinocchio shortnames of joints whose configuration is one angle.
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
# URDF words for the shortnames we reject, for messages when the URDF text cannot tell us.
_KIND_BY_SHORTNAME = {
    "JointModelRUBX": "continuous",
    "JointModelRUBY": "continuous",
    "JointModelRUBZ": "continuous",
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    "JointModelPX": "prismatic",
    "JointModelPY": "prismatic",
    "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
    "JointModelPlanar": "planar",
    "JointModelFreeFlyer": "floating",
    "JointModelSpherical": "spherical",
}


@dataclass(frozen=True)
class Arm:
    """One arm as configured: its URDF and the frame whose origin is the end-effector point."""

    urdf: Path
    frame: str


@dataclass(frozen=True)
class ArmInfo:
    """What the controller needs to know about an arm, read from its URDF.

    Attributes:
        nq: number of joints m (each one angle).
        joint_names: the joints from base to tip.
        lower: lower position limits [rad], shape (nq,).
        upper: upper position limits [rad], shape (nq,).
        velocity: velocity limits [rad/s], shape (nq,).
    """

    nq: int
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray


def inspect_arm(urdf: Path, frame: str) -> ArmInfo:
    """Check that a URDF describes a usable arm and read its joints and limits.

    Usable means: the file parses; ``frame`` exists; every moving joint is a bounded revolute
    joint (type ``revolute``, any axis); the moving joints form one serial chain; and the chain
    ends at ``frame`` (no joint comes after it). Fixed joints are allowed anywhere, including
    fixed side branches (sensors, flanges), since they do not change the kinematics.

    Continuous joints are rejected rather than handled: Pinocchio stores them as (cos, sin), and
    the controller needs position limits anyway.

    Args:
        urdf: path to the URDF file.
        frame: name of the end-effector frame (a link or joint name in the URDF).

    Returns:
        The arm's joint count, names and limits.

    Raises:
        ModelError: naming the problem (missing path, unknown frame with the frames that exist,
            the offending joint and its type, the branching point).
    """
    return checked_model(Path(urdf), frame)[2]


def checked_model(urdf: Path, frame: str) -> tuple[pin.Model, int, ArmInfo]:
    """Parse and validate; return the numeric model, the frame id and the ArmInfo."""
    if not urdf.is_file():
        raise ModelError(f"URDF file not found: {urdf}", value=str(urdf))
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except Exception as e:  # Pinocchio raises ValueError or RuntimeError depending on the fault.
        raise ModelError(f"cannot parse URDF {urdf}: {e}", value=str(urdf)) from e

    if not model.existFrame(frame):
        names = [f.name for f in model.frames if f.name != "universe"]
        raise ModelError(f"frame '{frame}' is not in {urdf}", value=frame, allowed=names)
    frame_id = model.getFrameId(frame)

    urdf_types = _urdf_joint_types(urdf)
    joints = range(1, model.njoints)  # joint 0 is Pinocchio's "universe"
    if not joints:
        raise ModelError(f"{urdf} has no moving joint", value=str(urdf))
    for j in joints:
        jname, short = model.names[j], model.joints[j].shortname()
        if short in _REVOLUTE:
            continue
        kind = urdf_types.get(jname) or _KIND_BY_SHORTNAME.get(short, short)
        extra = (
            " (Pinocchio gives it two configuration entries, cos and sin, and it has no position "
            "limits; declare it type=\"revolute\" with <limit lower=... upper=...>)"
            if kind == "continuous"
            else ""
        )
        raise ModelError(
            f"joint '{jname}' in {urdf} has type {kind}; only 1-DOF revolute joints are supported{extra}",
            value=jname,
        )
    mimic = [n for n in (model.names[j] for j in joints) if urdf_types.get(n + "#mimic")]
    if mimic:
        raise ModelError(f"mimic joints are not supported: {', '.join(mimic)}", value=mimic[0])

    # Pinocchio numbers joints depth first, so a serial chain has parent(j) == j - 1.
    for j in range(2, model.njoints):
        if model.parents[j] != j - 1:
            parent = model.parents[j]
            siblings = [model.names[k] for k in joints if model.parents[k] == parent]
            where = f"joint '{model.names[parent]}'" if parent else "the base (URDF root link)"
            raise ModelError(
                f"{urdf} is not a serial chain: joints {', '.join(siblings)} all hang from {where}",
                value=siblings,
            )
    last = model.njoints - 1
    owner = model.frames[frame_id].parentJoint
    if owner != last:
        after = [model.names[k] for k in range(owner + 1, model.njoints)]
        raise ModelError(
            f"frame '{frame}' does not end the chain: joints {', '.join(after)} come after it",
            value=frame,
        )

    info = ArmInfo(
        nq=int(model.nq),
        joint_names=tuple(model.names[j] for j in joints),
        lower=_frozen(model.lowerPositionLimit),
        upper=_frozen(model.upperPositionLimit),
        velocity=_frozen(model.velocityLimit),
    )
    return model, frame_id, info


def _urdf_joint_types(urdf: Path) -> dict[str, str]:
    """URDF joint name -> its type word, plus ``name#mimic`` keys for mimic joints.

    Only for messages and the mimic check; Pinocchio has already parsed the file, so an XML
    error here just means less detail.
    """
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError):
        return {}
    types: dict[str, str] = {}
    for joint in root.iter("joint"):
        jname = joint.get("name", "")
        types[jname] = joint.get("type", "")
        if joint.find("mimic") is not None:
            types[jname + "#mimic"] = "yes"
    return types


def _frozen(values: np.ndarray) -> np.ndarray:
    """A read-only float copy, so a frozen ArmInfo stays unchanged."""
    out = np.array(values, dtype=float).reshape(-1)
    out.setflags(write=False)
    return out

