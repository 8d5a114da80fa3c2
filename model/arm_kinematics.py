"""Symbolic forward kinematics of one arm, derived by Pinocchio from a URDF.

The controller needs the end-effector position p(theta) and rotation R(theta) as CasADi SX
expressions so that it can differentiate and code-generate them. Pinocchio computes them on a
model cast to ``casadi::SX``. Two routes lead there:

* ``pinocchio.casadi`` (conda-forge, robotpkg and source builds): used directly.
* ``cpp-helper``: the pip wheels lack ``pinocchio.casadi`` but ship the C++ headers of the same
  interface, so a small C++ program (``cpp/pinocchio_fk.cpp``) is compiled once with g++, run per
  URDF, and the Function it saves is read back with ``casadi.Function.load``. The binary and the
  saved Functions are cached (see :func:`cache_dir`).

Angles are in rad, lengths in m, velocities in rad/s.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import importlib.metadata
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import casadi
import numpy as np
import pinocchio as pin

from pcvcc.errors import BuildError, ConfigError, ModelError

_CPP_SOURCE = Path(__file__).resolve().parent / "cpp" / "pinocchio_fk.cpp"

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

# Used only if Pinocchio's CMake export cannot be read; taken from pin 4.1.0's pinocchioTargets.cmake.
_FALLBACK_DEFINES = (
    "BOOST_MPL_LIMIT_LIST_SIZE=30",
    "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "BOOST_FUSION_INVOKE_MAX_ARITY=12",
    "PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
    "PINOCCHIO_WITH_URDFDOM",
    "PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3",
    "PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0",
    "PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0",
)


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


def route() -> str:
    """Which way this machine builds the symbolic kinematics.

    Returns:
        ``"pinocchio.casadi"`` if Pinocchio's CasADi Python module imports, else ``"cpp-helper"``.
    """
    return "pinocchio.casadi" if _cpin() is not None else "cpp-helper"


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
    return _checked_model(Path(urdf), frame)[2]


def arm_fk_function(urdf: Path, frame: str, name: str = "arm_fk") -> casadi.Function:
    """Build the SX Function ``name(theta) -> (p, R)`` of one frame, derived by Pinocchio.

    Args:
        urdf: path to the URDF file (fixed base: the URDF root link is the arm base frame).
        frame: the frame whose placement is computed.
        name: the Function's name; a C identifier, since it ends up in generated code.

    Returns:
        An SX Function with input ``theta`` (nq x 1, [rad]) and outputs ``p`` (3 x 1, [m], frame
        origin in the URDF root frame), ``R`` (3 x 3, frame orientation in the root frame) and
        ``J`` (3 x nq, dp/dtheta from Pinocchio's geometric frame Jacobian, far fewer operations
        than differentiating ``p``). Calling it with SX arguments inlines the expressions.

    Raises:
        ModelError: the URDF or frame is unusable (see :func:`inspect_arm`).
        ConfigError: ``name`` is not a C identifier.
        BuildError: the C++ helper cannot be built or fails (``cpp-helper`` route only).
    """
    urdf = Path(urdf).resolve()
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
        raise ConfigError(f"Function name {name!r} is not a C identifier", value=name)
    model, frame_id, info = _checked_model(urdf, frame)
    cpin = _cpin()
    if cpin is not None:
        return _fk_with_pinocchio_casadi(cpin, model, frame_id, name)
    f = casadi.Function.load(str(_saved_function(urdf, frame, name)))
    if not f.is_a("SXFunction") or f.size1_in(0) != info.nq or f.name_out() != ["p", "R", "J"]:
        raise BuildError(f"the helper's Function for {urdf} is not an SX Function of {info.nq} angles")
    return f


def cache_dir() -> Path:
    """Where the helper binary and saved Functions live.

    Returns:
        ``$PCVCC_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/pcvcc``, else ``~/.cache/pcvcc``.
    """
    if os.environ.get("PCVCC_CACHE_DIR"):
        return Path(os.environ["PCVCC_CACHE_DIR"]).expanduser().resolve()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return (base / "pcvcc").resolve()


# --- model checks -----------------------------------------------------------------------------


def _checked_model(urdf: Path, frame: str) -> tuple[pin.Model, int, ArmInfo]:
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


# --- route 1: pinocchio.casadi ----------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _cpin():
    """The ``pinocchio.casadi`` module, or None where this Pinocchio build lacks it."""
    try:
        import pinocchio.casadi as cpin  # noqa: PLC0415 - optional, absent from pip wheels
    except ImportError:
        return None
    return cpin


def _snapped_placement(M: pin.SE3) -> pin.SE3:
    """The C++ helper's snap: entries within 1e-15 of 0 or +-1 become exact (cos(pi/2) = 6e-17
    would otherwise be a live operand in every product of the symbolic kinematics)."""
    def snap(a: np.ndarray) -> np.ndarray:
        out = a.copy()
        for v in (0.0, 1.0, -1.0):
            out[np.abs(out - v) < 1e-15] = v
        return out

    return pin.SE3(snap(M.rotation), snap(M.translation))


def _fk_with_pinocchio_casadi(cpin, model: pin.Model, frame_id: int, name: str) -> casadi.Function:
    model = model.copy()
    for i in range(len(model.jointPlacements)):
        model.jointPlacements[i] = _snapped_placement(model.jointPlacements[i])
    for i in range(len(model.frames)):
        frame = model.frames[i]
        frame.placement = _snapped_placement(frame.placement)
        model.frames[i] = frame
    cmodel = cpin.Model(model)
    cdata = cmodel.createData()
    theta = casadi.SX.sym("theta", model.nq)
    cpin.computeJointJacobians(cmodel, cdata, theta)
    cpin.updateFramePlacements(cmodel, cdata)
    placement = cdata.oMf[frame_id]
    p = casadi.SX(placement.translation)
    R = casadi.SX(placement.rotation)
    J = casadi.SX(cpin.getFrameJacobian(cmodel, cdata, frame_id, cpin.LOCAL_WORLD_ALIGNED))[0:3, :]
    return casadi.Function(name, [theta], [p, R, J], ["theta"], ["p", "R", "J"])


# --- route 2: the C++ helper ------------------------------------------------------------------


@dataclass(frozen=True)
class _Toolchain:
    cxx: tuple[str, ...]
    include_dirs: tuple[Path, ...]
    lib_dirs: tuple[Path, ...]
    defines: tuple[str, ...]


def _saved_function(urdf: Path, frame: str, name: str) -> Path:
    """The helper's saved Function for this URDF, frame and name, exported if not cached."""
    binary = _helper_binary()
    key = _sha256(binary.name.encode(), urdf.read_bytes(), frame.encode(), name.encode())
    target = cache_dir() / f"fk-{key[:24]}.casadi"
    if target.is_file():
        return target
    # No lock: the helper is quick and deterministic, and os.replace makes a concurrent
    # duplicate export harmless.
    with _temp_path(target) as tmp:
        _run(
            [str(binary), str(urdf), frame, name, str(tmp)],
            f"the Pinocchio-CasADi helper failed on {urdf}",
        )
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would hide the cache from other users of the dir
    return target


def _helper_binary() -> Path:
    """The compiled helper, built under a lock on first use."""
    tc = _toolchain()
    # the source's bytes are in the key; its path is not, so that an installed copy and a source
    # checkout of the same version share one build
    flags = [f for f in _compile_command(tc, Path("OUT")) if f != str(_CPP_SOURCE)]
    key = _sha256(
        _CPP_SOURCE.read_bytes(),
        casadi.__version__.encode(),
        _pinocchio_versions().encode(),
        _compiler_version(tc.cxx).encode(),
        # Flags and rpaths too: a binary made for another environment must not be reused.
        "\0".join(flags).encode(),
    )
    target = cache_dir() / f"pinocchio_fk-{key[:24]}"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target.parent / "pinocchio_fk.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process may be compiling the same binary
        if target.is_file():
            return target
        _check_headers(tc)
        print("pcvcc: building the Pinocchio-CasADi helper (first use, about a minute)...", file=sys.stderr)
        with _temp_path(target) as tmp:
            _run(_compile_command(tc, tmp), "compiling the Pinocchio-CasADi helper failed")
            os.chmod(tmp, 0o755)
    return target


def _toolchain() -> _Toolchain:
    """Compiler, include and library paths, found from the installed packages."""
    cxx = tuple(shlex.split(os.environ.get("CXX") or "g++"))
    if not cxx or shutil.which(cxx[0]) is None:
        raise BuildError(
            f"C++ compiler '{cxx[0] if cxx else ''}' not found; install g++ (e.g. apt-get install g++)"
        )
    casadi_dir = Path(casadi.__file__).resolve().parent
    prefix = _pinocchio_prefix()
    include = prefix / "include"
    includes = [include, casadi_dir / "include", casadi_dir / "include" / "eigen3"]
    # urdfdom's pip/cmeel packages put their headers one level down.
    includes += [d for d in (include / "urdfdom_headers", include / "urdfdom") if d.is_dir()]
    return _Toolchain(
        cxx=cxx,
        include_dirs=tuple(includes),
        lib_dirs=(prefix / "lib", casadi_dir),
        defines=_pinocchio_defines(prefix),
    )


def _pinocchio_prefix() -> Path:
    """The install prefix holding Pinocchio's headers (``cmeel.prefix`` for the pip wheels)."""
    for parent in Path(pin.__file__).resolve().parents:
        if (parent / "include" / "pinocchio").is_dir():
            return parent
    raise BuildError(
        "Pinocchio's C++ headers are not installed next to the pinocchio module; "
        "install them with `pip install pin` (brings libpinocchio)"
    )


def _pinocchio_defines(prefix: Path) -> tuple[str, ...]:
    """Compile definitions that Pinocchio's CMake export requires of its users.

    Without them the build fails inside boost::variant ("wrong number of template arguments").
    Collision support is left out: the helper does not use it, and it would need coal's headers.
    """
    targets = prefix / "lib" / "cmake" / "pinocchio" / "pinocchioTargets.cmake"
    try:
        text = targets.read_text()
    except OSError:
        return _FALLBACK_DEFINES
    defines: list[str] = []
    for target in ("pinocchio_headers", "pinocchio_default", "pinocchio_parsers"):
        block = re.search(
            rf"set_target_properties\(pinocchio::{target} PROPERTIES(.*?)\n\)", text, re.DOTALL
        )
        found = block and re.search(r'INTERFACE_COMPILE_DEFINITIONS "([^"]*)"', block.group(1))
        for d in found.group(1).split(";") if found else ():
            if d and "$<" not in d and "COLLISION" not in d and "HPP_FCL" not in d and d not in defines:
                defines.append(d)
    return tuple(defines) if "PINOCCHIO_WITH_URDFDOM" in defines else _FALLBACK_DEFINES


def _check_headers(tc: _Toolchain) -> None:
    """Fail before a minute-long compile if a package's headers or libraries are missing."""
    needs = [
        ("casadi/casadi.hpp", "casadi (pip install casadi)"),
        ("Eigen/Core", "casadi (pip install casadi; it ships Eigen)"),
        ("pinocchio/autodiff/casadi.hpp", "libpinocchio (pip install pin libpinocchio)"),
        ("boost/variant.hpp", "cmeel-boost (pip install pin)"),
        ("urdf_model/model.h", "cmeel-urdfdom-headers (pip install cmeel-urdfdom-headers)"),
        ("urdf_parser/urdf_parser.h", "cmeel-urdfdom (pip install cmeel-urdfdom)"),
    ]
    for header, package in needs:
        if not any((d / header).is_file() for d in tc.include_dirs):
            raise BuildError(f"header {header} not found; install {package}", value=header)
    for lib, package in [("libpinocchio_parsers.so", "libpinocchio"), ("libcasadi.so", "casadi")]:
        if not any((d / lib).exists() for d in tc.lib_dirs):
            raise BuildError(f"library {lib} not found; install {package} with pip", value=lib)


def _compile_command(tc: _Toolchain, output: Path) -> list[str]:
    # -O1 compiled faster than -O0 here (less code to emit), and the helper runs in milliseconds.
    cmd = [*tc.cxx, "-std=c++17", "-O1"]
    cmd += [f"-D{d}" for d in tc.defines]
    cmd += [f"-I{d}" for d in tc.include_dirs]
    cmd += [str(_CPP_SOURCE), "-o", str(output)]
    cmd += [f"-L{d}" for d in tc.lib_dirs]
    cmd += ["-lpinocchio_parsers", "-lpinocchio_default", "-lurdfdom_model", "-lcasadi"]
    cmd += [f"-Wl,-rpath,{d}" for d in tc.lib_dirs]
    return cmd


def _compiler_version(cxx: tuple[str, ...]) -> str:
    out = _run([*cxx, "--version"], "cannot run the C++ compiler")
    return out.splitlines()[0] if out else ""


def _pinocchio_versions() -> str:
    versions = [pin.__version__]
    for dist in ("pin", "libpinocchio"):
        with contextlib.suppress(importlib.metadata.PackageNotFoundError):
            versions.append(f"{dist}={importlib.metadata.version(dist)}")
    return ";".join(versions)


def _run(cmd: list[str], what: str) -> str:
    """Run a command; raise BuildError with its stderr if it fails. Returns stdout."""
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as e:
        raise BuildError(f"{what}: cannot run {cmd[0]}: {e}") from e
    if done.returncode != 0:
        raise BuildError(f"{what} (exit status {done.returncode}):\n{_error_excerpt(done.stderr)}")
    return done.stdout


def _error_excerpt(stderr: str, limit: int = 4000) -> str:
    """The lines that say what went wrong; g++'s template errors run to megabytes."""
    lines = [ln for ln in stderr.splitlines() if "error" in ln.lower()] or stderr.splitlines()[-30:]
    text = "\n".join(lines)
    return text if len(text) <= limit else text[:limit] + "\n[...]"


@contextlib.contextmanager
def _temp_path(target: Path) -> Iterator[Path]:
    """A fresh path beside ``target``, moved onto it atomically if the block succeeds."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def _sha256(*parts: bytes) -> str:
    h = hashlib.sha256()
    for part in parts:
        # Length prefixes keep ("ab", "c") and ("a", "bc") apart.
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()
