"""An arm from any URDF: the chain of joints from a base link to a frame, every other joint locked.

A published URDF is rarely just an arm: fingers hang after the tip frame (Franka Panda), a
two-arm robot carries the other arm (Baxter), joints sit above the link the arm should start
at. pcvcc takes the chain from a `base` link (default: the URDF's root link) to the `frame`
whose origin is the end-effector point, and locks every joint off that chain, at zero or at a
configured value (Pinocchio's buildReducedModel). The chain's joints must be revolute or
continuous; a continuous joint becomes a revolute joint without position limits, so that the
controller sees one angle per joint (Pinocchio would store it as cos and sin).

The result is one numeric Pinocchio model per arm (`ArmModel.model`): the chain only, its root
frame the base link, quarter turns exact (see snapped_rpy and SNAP_TOL). Both symbolic routes
(pinocchio.casadi and the C++ helper, which loads this very model serialized) and the Python
plant are built from it, so they cannot disagree about what was locked or snapped.

Angles are in rad, lengths in m, velocities in rad/s.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pcvcc.errors import ModelError, one_line

# Quarter turns, exact. ROS files write pi/2 with 11 digits (1.57079632679, 4.9e-12 off), pi as
# 3.14159265359, some with 9 (1.570796327, 2.1e-10 off): each URDF rpy angle within
# QUARTER_TURN_TOL of a multiple of pi/2 is read as that multiple (in the text, before Pinocchio
# parses it), so that no entry within 1e-9 of 0 or +-1 is left over from a rounded quarter turn.
# Even an exact quarter turn parses to cos(pi/2) = 6e-17 rather than 0, so every placement entry
# within SNAP_TOL of 0 or +-1 is then made exact. Cast to SX, either leftover would be a live
# operand in every product of the symbolic kinematics (ghost constants in the C). The change to
# the kinematics is below 1e-9 m per metre of arm; an angle or entry that is small on purpose
# (a 1e-6 rad tilt) is kept.
QUARTER_TURN_TOL = 1e-9
SNAP_TOL = 1e-15
_RPY = re.compile(r"""(\brpy\s*=\s*)(["'])([^"']*)\2""")

# a link's name while the reduction runs, where a joint has the same name (_reduced_model): no
# URDF name holds these characters
SHARED_LINK_MARK = "\x1fpcvcc-link"

# Arm.frame_type's words and the Pinocchio frame types each accepts, in order of preference (a
# joint locked off the chain becomes a fixed joint's frame in the reduced model)
FRAME_TYPES = {"": (pin.FrameType.BODY, pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT, pin.FrameType.OP_FRAME,
                    pin.FrameType.SENSOR),
               "link": (pin.FrameType.BODY,),
               "joint": (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT)}

# Pinocchio shortnames of joints whose configuration is one angle.
_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
# Continuous joints (configuration (cos, sin)) and the revolute joint each becomes.
_UNBOUNDED = {"JointModelRUBX": pin.JointModelRX, "JointModelRUBY": pin.JointModelRY,
              "JointModelRUBZ": pin.JointModelRZ, "JointModelRevoluteUnboundedUnaligned": None}
# URDF words for the other shortnames, for messages when the URDF text cannot tell us.
_KIND_BY_SHORTNAME = {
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
    """One arm as configured.

    Attributes:
        urdf: the URDF file, unedited.
        frame: the frame (link or joint name) whose origin is the end-effector point.
        frame_type: which kind of frame `frame` names, when a link and a joint share the name
            (published URDFs do this: a gripper's stator link and the joint that carries it):
            "link", "joint", or "" (the default) for the link when there is one (FRAME_TYPES).
        base: the link the arm's chain starts at; its frame is the arm's base frame ("": the
            URDF's root link).
        lock: (joint, value) pairs: joints off the chain held at these values [rad or m]; every
            other joint off the chain is held at zero.
        mount_rpy: the base frame's orientation on the platform, URDF roll-pitch-yaw [rad];
            zeros: base axes along the platform's.
    """

    urdf: Path
    frame: str
    base: str = ""
    frame_type: str = ""
    lock: tuple[tuple[str, float], ...] = ()
    mount_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ArmInfo:
    """What the controller needs to know about an arm, read from its URDF.

    Attributes:
        nq: number of joints m on the chain (each one angle).
        joint_names: the chain's joints from base to tip.
        lower: lower position limits [rad], shape (nq,); -inf for a continuous joint.
        upper: upper position limits [rad], shape (nq,); +inf for a continuous joint.
        velocity: velocity limits [rad/s], shape (nq,); +inf where the URDF gives none (or 0).
        continuous: per joint, whether the URDF declares it continuous.
        base: the base link (the URDF's root link when none was configured).
        frame: the end-effector frame.
        locked: (joint, value) of every joint held off the chain [rad or m]; None for a joint
            of several coordinates, held at its neutral configuration.
    """

    nq: int
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    continuous: tuple[bool, ...]
    base: str
    frame: str
    locked: tuple[tuple[str, float | None], ...]


@dataclass(frozen=True, eq=False)
class ArmModel:
    """The arm's chain as one numeric Pinocchio model (see the module docstring).

    Attributes:
        model: joints 1..m are the chain, all revolute (one angle each); its universe frame
            is the base link. Shared: never modify it (make Data with `model.createData()`).
        frame_id: the end-effector frame's index in `model`.
        info: joint names and limits.
    """

    model: pin.Model
    frame_id: int
    info: ArmInfo

    def binary(self) -> bytes:
        """The model in Pinocchio's binary serialization (what the C++ helper loads)."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "arm.bin"
            self.model.saveToBinary(str(path))
            return path.read_bytes()


def inspect_arm(arm: Arm) -> ArmInfo:
    """Check that an arm can be used and read its chain's joints and limits.

    Raises:
        ModelError: naming the problem (see arm_model).
    """
    return arm_model(arm).info


def arm_model(arm: Arm) -> ArmModel:
    """The arm's chain model, built once per process and URDF content (see the module docstring).

    Usable means: the file parses; `frame` and `base` exist and `frame` lies below `base`; every
    joint on the chain between them is revolute or continuous and not a mimic joint; every lock
    names a joint off the chain, with a value inside its limits.

    Raises:
        ModelError: naming the problem (missing file, unknown frame or link with those that
            exist, the offending joint and its type, a lock value and the joint's range).
    """
    urdf = Path(arm.urdf)
    if not urdf.is_file():
        raise ModelError(f"URDF file not found: {urdf}", value=str(urdf))
    digest = hashlib.sha256(urdf.read_bytes()).hexdigest()
    if arm.frame_type not in FRAME_TYPES:
        raise ModelError(f"frame_type '{arm.frame_type}' is not a kind of frame", value=arm.frame_type,
                         allowed=[k for k in FRAME_TYPES if k])
    try:
        return _arm_model(str(urdf.resolve()), digest, arm.frame, arm.frame_type, arm.base, tuple(sorted(arm.lock)))
    except ModelError:
        raise
    except Exception as e:   # Pinocchio's own checks (ValueError, RuntimeError, ...): one line naming the file
        raise ModelError(f"cannot use URDF {urdf}: {one_line(e)}", value=str(urdf)) from e


def snapped_angle(angle: float) -> float:
    """`angle` [rad], or the multiple of pi/2 it is within QUARTER_TURN_TOL of."""
    if not math.isfinite(angle):
        return float(angle)   # left to Pinocchio's parser (and _check_geometry) to refuse
    k = round(angle / (math.pi / 2))
    return k * (math.pi / 2) if abs(angle - k * (math.pi / 2)) < QUARTER_TURN_TOL else float(angle)


def snapped_rpy(urdf_text: str) -> str:
    """The URDF text with every rpy angle snapped (snapped_angle); everything else unchanged."""

    def fix(match: re.Match) -> str:
        try:
            angles = [snapped_angle(float(v)) for v in match.group(3).split()]
        except ValueError:
            return match.group(0)  # not numbers: let Pinocchio's parser say what is wrong
        return f"{match.group(1)}{match.group(2)}{' '.join(repr(a) for a in angles)}{match.group(2)}"

    return _RPY.sub(fix, urdf_text)


def snapped(values: np.ndarray) -> np.ndarray:
    """A copy with entries within SNAP_TOL of 0 or +-1 made exact."""
    out = np.array(values, dtype=float)
    for v in (0.0, 1.0, -1.0):
        out[np.abs(out - v) < SNAP_TOL] = v
    return out


def snapped_placement(M: pin.SE3) -> pin.SE3:
    """A placement with its rotation and translation entries snapped."""
    return pin.SE3(snapped(M.rotation), snapped(M.translation))


# --------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=32)
def _arm_model(urdf_path: str, digest: str, frame: str, frame_type: str, base: str,
               lock: tuple[tuple[str, float], ...]) -> ArmModel:
    """arm_model's work; `digest` (the file's SHA-256) keys the cache on the URDF's content."""
    urdf = Path(urdf_path)
    with _stderr_captured() as said:
        try:
            full = pin.buildModelFromXML(snapped_rpy(urdf.read_text(errors="replace")))
        except Exception as e:  # Pinocchio raises ValueError or RuntimeError depending on the fault.
            error = e
        else:
            error = None
    # urdfdom writes what is wrong to stderr, several lines each; its first says it best
    complaints = [ln.strip().removeprefix("Error:").strip() for ln in said() if ln.strip().startswith("Error:")]
    if error is not None:
        raise ModelError(f"cannot parse URDF {urdf}: {complaints[0] if complaints else one_line(error)}",
                         value=str(urdf)) from error
    if complaints:   # parsed all the same, the faulty element skipped (an inertial, say): one line says so
        print(f"pcvcc: note: URDF {urdf}: {complaints[0]} (the parser skipped it)", file=sys.stderr)
    tip = frame_index(full, frame, frame_type, urdf)

    urdf_types = _urdf_joint_types(urdf)
    _check_limits(full, urdf)
    base_name = base or _root_link(full, urdf)
    base_joint = _link_joint(full, base_name, urdf)
    chain = _chain(full, base_joint, full.frames[tip].parentJoint, base_name, frame, urdf)
    _check_geometry(full, chain, urdf)
    for j in chain:
        name, short = full.names[j], full.joints[j].shortname()
        if short not in _REVOLUTE and short not in _UNBOUNDED:
            kind = urdf_types.get(name) or _KIND_BY_SHORTNAME.get(short, short)
            raise ModelError(
                f"joint '{name}' in {urdf} has type {kind} and lies on the chain from '{base_name}' to '{frame}'; "
                "the chain's joints must be revolute or continuous (joints off the chain are locked)", value=name)
        if urdf_types.get(name + "#mimic"):
            raise ModelError(f"joint '{name}' on the chain from '{base_name}' to '{frame}' is a mimic joint; "
                             "mimic joints are supported only off the chain (locked)", value=name)

    locked_ids = [j for j in range(1, full.njoints) if j not in chain]
    q_ref, locked = _reference_configuration(full, chain, locked_ids, dict(lock), urdf)
    reduced = _reduced_model(full, locked_ids, q_ref)
    model = _rebased_revolute_chain(reduced, base_name)
    frame_id = frame_index(model, frame, frame_type, urdf)
    if model.nq != len(chain) or model.nv != len(chain):
        raise ModelError(f"reducing {urdf} to the chain from '{base_name}' to '{frame}' left {model.nq} "
                         f"coordinates for {len(chain)} joints", value=frame)
    continuous = tuple(full.joints[j].shortname() in _UNBOUNDED for j in chain)
    velocity = np.array([v if v > 0 and math.isfinite(v) else math.inf for v in model.velocityLimit])
    info = ArmInfo(nq=int(model.nq), joint_names=tuple(model.names[1:]),
                   lower=_frozen(model.lowerPositionLimit), upper=_frozen(model.upperPositionLimit),
                   velocity=_frozen(velocity), continuous=continuous, base=base_name, frame=frame, locked=locked)
    return ArmModel(model=model, frame_id=frame_id, info=info)


@contextlib.contextmanager
def _stderr_captured():
    """Collect what C++ code writes to file descriptor 2 meanwhile (urdfdom's parse errors), so
    that it reaches the user inside one error line instead of as loose lines; yields a function
    returning those lines."""
    lines: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode(errors="replace").splitlines())


def frame_index(model: pin.Model, name: str, frame_type: str, urdf: Path) -> int:
    """The index of the frame `name` of a kind `frame_type` accepts (FRAME_TYPES), the first kind
    in its order of preference when several frames share the name. pcvcc looks frames up by name
    only through here (Pinocchio's getFrameId without a type refuses a name a link and a joint
    share)."""
    named = [i for i, f in enumerate(model.frames) if f.name == name]
    for kind in FRAME_TYPES[frame_type]:
        found = [i for i in named if model.frames[i].type == kind]
        if found:
            return found[0]
    if named:
        kinds = ", ".join(str(model.frames[i].type).rsplit(".", 1)[-1].lower() for i in named)
        raise ModelError(f"frame '{name}' in {urdf} is not a {frame_type} (it is: {kinds})", value=name)
    names = sorted({f.name for f in model.frames if f.name != "universe"})
    raise ModelError(f"frame '{name}' is not in {urdf}", value=name, allowed=names)


def _check_limits(model: pin.Model, urdf: Path) -> None:
    """Every one-coordinate joint's limits are numbers, lower <= upper, and its velocity limit is
    not negative: NaN or inverted limits would reach the IK, the step and the C as they are."""
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nq != 1:
            continue
        lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
        vel = float(model.velocityLimit[jm.idx_v])
        name = model.names[j]
        if math.isnan(lo) or math.isnan(hi) or lo > hi:
            raise ModelError(f"joint '{name}' in {urdf} has position limits [{lo:g}, {hi:g}]: they must be numbers "
                             "with lower <= upper", value=name)
        if math.isnan(vel) or vel < 0:
            raise ModelError(f"joint '{name}' in {urdf} has velocity limit {vel:g}: it must be a number >= 0",
                             value=name)


def _check_geometry(model: pin.Model, chain: list[int], urdf: Path) -> None:
    """Every placement and inertial is finite and every chain joint turns about an axis (urdfdom
    lets a NaN origin or a zero axis through; the kinematics would carry them into the C, the
    inertials into the MuJoCo plant)."""
    for j in range(1, model.njoints):
        M = model.jointPlacements[j]
        if not (np.all(np.isfinite(M.translation)) and np.all(np.isfinite(M.rotation))):
            raise ModelError(f"joint '{model.names[j]}' in {urdf} has an origin that is not finite", value=model.names[j])
        I = model.inertias[j]
        if not (math.isfinite(I.mass) and np.all(np.isfinite(I.lever)) and np.all(np.isfinite(I.inertia))):
            raise ModelError(f"a link moved by joint '{model.names[j]}' in {urdf} has an inertial that is not finite "
                             "(mass, origin or inertia)", value=model.names[j])
    for f in model.frames:
        if not (np.all(np.isfinite(f.placement.translation)) and np.all(np.isfinite(f.placement.rotation))):
            raise ModelError(f"frame '{f.name}' in {urdf} has an origin that is not finite", value=f.name)
    for j in chain:
        jm = model.joints[j]
        if jm.shortname() in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
            axis = np.asarray(jm.extract().axis)
            if not (np.all(np.isfinite(axis)) and np.linalg.norm(axis) > 0):
                raise ModelError(f"joint '{model.names[j]}' in {urdf} has axis {axis.tolist()}: it needs a direction",
                                 value=model.names[j])


def _root_link(model: pin.Model, urdf: Path) -> str:
    """The URDF's root link: the body frame hung directly from the universe frame."""
    root = next((f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentFrame == 0), None)
    if root is None:
        raise ModelError(f"{urdf} has no root link", value=str(urdf))
    return root


def _link_joint(model: pin.Model, link: str, urdf: Path) -> int:
    """The joint a link moves with (0: the universe)."""
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    if link not in links:
        raise ModelError(f"base link '{link}' is not a link of {urdf}", value=link, allowed=links)
    return model.frames[model.getFrameId(link, pin.FrameType.BODY)].parentJoint


def _chain(model: pin.Model, base_joint: int, tip_joint: int, base: str, frame: str, urdf: Path) -> list[int]:
    """The joints from below `base_joint` down to `tip_joint`, base first."""
    chain = []
    j = tip_joint
    while j != base_joint:
        if j == 0:
            raise ModelError(f"frame '{frame}' does not hang below base link '{base}' in {urdf}: "
                             "no chain of joints leads from the base to it", value=frame)
        chain.append(j)
        j = model.parents[j]
    if not chain:
        raise ModelError(f"no moving joint between base link '{base}' and frame '{frame}' in {urdf}", value=frame)
    return chain[::-1]


def _reference_configuration(full: pin.Model, chain: list[int], locked_ids: list[int], lock: dict[str, float],
                             urdf: Path) -> tuple[np.ndarray, tuple[tuple[str, float | None], ...]]:
    """The full model's configuration the locked joints are held at, and (name, value) of each.

    A locked joint is held at its configured value, else at zero (or, where zero lies outside
    its limits, at the limit nearest to zero).
    """
    names = {full.names[j]: j for j in range(1, full.njoints)}
    off_chain = [full.names[j] for j in locked_ids]
    for name in lock:
        if name not in names:
            raise ModelError(f"lock: joint '{name}' is not in {urdf}", value=name, allowed=off_chain)
        if names[name] in chain:
            raise ModelError(f"lock: joint '{name}' is on the arm's chain; only joints off it can be locked",
                             value=name, allowed=off_chain)
    q = pin.neutral(full)
    locked: list[tuple[str, float | None]] = []
    for j in locked_ids:
        name, jm = full.names[j], full.joints[j]
        iq, short = jm.idx_q, jm.shortname()
        value = lock.get(name)
        if jm.nq == 1:
            lo, hi = float(full.lowerPositionLimit[iq]), float(full.upperPositionLimit[iq])
            if value is None:
                value = min(max(0.0, lo), hi)
            elif not lo <= value <= hi:
                raise ModelError(f"lock: joint '{name}' = {value:g} is outside its range [{lo:g}, {hi:g}]",
                                 value=value, allowed=f"[{lo:g}, {hi:g}]")
            q[iq] = value
        elif short in _UNBOUNDED:
            value = 0.0 if value is None else float(value)
            q[iq:iq + 2] = (math.cos(value), math.sin(value))
        elif value is not None:
            raise ModelError(f"lock: joint '{name}' has {jm.nq} coordinates; it can only be held at its neutral "
                             "configuration (leave it out of lock)", value=name)
        locked.append((name, None if value is None else float(value)))
    return q, tuple(locked)


def _reduced_model(full: pin.Model, locked_ids: list[int], q_ref: np.ndarray) -> pin.Model:
    """pin.buildReducedModel, where a link and a joint may share a name.

    Pinocchio's reduction finds each frame's parent frame again by its name alone, which fails
    ("Several frames match the filter") on a name that a link and a joint share, whichever frame
    is the hand. URDF names are unique among links and among joints, so only a link can meet a
    joint: such links are renamed for the reduction (SHARED_LINK_MARK) and named back after it.
    """
    counts = Counter(f.name for f in full.frames)
    shared = {i for i, f in enumerate(full.frames) if counts[f.name] > 1 and f.type == pin.FrameType.BODY}
    if not shared:
        return pin.buildReducedModel(full, locked_ids, q_ref)
    marked = full.copy()
    for i in shared:
        frame = marked.frames[i]
        frame.name += SHARED_LINK_MARK
        marked.frames[i] = frame
    reduced = pin.buildReducedModel(marked, locked_ids, q_ref)
    for i, frame in enumerate(reduced.frames):
        if frame.type == pin.FrameType.BODY and frame.name.endswith(SHARED_LINK_MARK):
            frame.name = frame.name.removesuffix(SHARED_LINK_MARK)
            reduced.frames[i] = frame
    return reduced


def _rebased_revolute_chain(reduced: pin.Model, base: str) -> pin.Model:
    """The reduced model rebuilt: every joint revolute (continuous ones without position
    limits), placements relative to the base link, every placement snapped."""
    base_id = reduced.getFrameId(base, pin.FrameType.BODY)
    to_base = reduced.frames[base_id].placement.inverse()  # the base link hangs from the universe now
    out = pin.Model()
    out.name = reduced.name
    for j in range(1, reduced.njoints):
        jm, parent = reduced.joints[j], reduced.parents[j]
        placement = reduced.jointPlacements[j]
        if parent == 0:
            placement = to_base * placement
        iq, iv = jm.idx_q, jm.idx_v
        short = jm.shortname()
        if short in _UNBOUNDED:
            make = _UNBOUNDED[short]
            joint = make() if make is not None else pin.JointModelRevoluteUnaligned(jm.extract().axis)
            lo, hi = np.array([-math.inf]), np.array([math.inf])
        else:
            joint = jm
            lo, hi = reduced.lowerPositionLimit[iq:iq + 1], reduced.upperPositionLimit[iq:iq + 1]
        out.addJoint(parent, joint, snapped_placement(placement), reduced.names[j],
                     reduced.effortLimit[iv:iv + 1], reduced.velocityLimit[iv:iv + 1], lo, hi)
        out.appendBodyToJoint(j, reduced.inertias[j], pin.SE3.Identity())
    # frames in the same order, so that every frame keeps its index (and parentFrame stays valid)
    for f in list(reduced.frames)[1:]:
        placement = to_base * f.placement if f.parentJoint == 0 else f.placement
        out.addFrame(pin.Frame(f.name, f.parentJoint, f.parentFrame, snapped_placement(placement), f.type), False)
    return out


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
