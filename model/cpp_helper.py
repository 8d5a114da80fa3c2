"""The C++ helper of the ``cpp-helper`` route: Pinocchio's CasADi interface from the pip wheels.

The pip wheels lack ``pinocchio.casadi`` but ship the C++ headers of the same interface, so a
small C++ program (``cpp/pinocchio_fk.cpp``) is compiled once with g++, run per arm on the arm's
chain model (pcvcc.model.urdf.ArmModel, handed over in Pinocchio's binary serialization, so that
this route builds on exactly the model the Python side built), and the Function it saves is
read back with ``casadi.Function.load``. The binary and the saved Functions are cached
(pcvcc.locations.cache_dir), keyed by everything they are built from.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import importlib.metadata
import os
import re
import shlex
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi
import pinocchio as pin

from pcvcc.errors import BuildError
from pcvcc.files import atomic_path
from pcvcc.locations import cache_dir
from pcvcc.tools import run_tool

_CPP_SOURCE = Path(__file__).resolve().parent / "cpp" / "pinocchio_fk.cpp"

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
class _Toolchain:
    cxx: tuple[str, ...]
    include_dirs: tuple[Path, ...]
    lib_dirs: tuple[Path, ...]
    defines: tuple[str, ...]


def saved_function(model: bytes, frame_id: int, name: str, what: str) -> Path:
    """The helper's saved Function for this model, frame and name, exported if not cached.

    Args:
        model: the arm's chain model in Pinocchio's binary serialization (ArmModel.binary()).
        frame_id: the end-effector frame's index in it.
        name: the Function's name.
        what: the arm in words (its URDF), for the error message.
    """
    binary = _helper_binary()
    key = _sha256(binary.name.encode(), model, str(frame_id).encode(), name.encode())
    target = cache_dir() / f"fk-{key[:24]}.casadi"
    if target.is_file():
        return target
    # No lock: the helper is quick and deterministic, and os.replace makes a concurrent
    # duplicate export harmless (each process hands the helper its own copy of the model).
    with tempfile.TemporaryDirectory() as folder, atomic_path(target) as tmp:
        model_file = Path(folder) / "arm.bin"
        model_file.write_bytes(model)
        _run([str(binary), str(model_file), str(frame_id), name, str(tmp)],
             f"the Pinocchio-CasADi helper failed on {what}")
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
        # measured: 72 s on an idle 2-core machine, 246 s on one at a load of 3.3 (docs/install.md)
        print("pcvcc: building the Pinocchio-CasADi helper (first use: 72 s measured on an idle 2-core machine, "
              "4 min on a busy one; cached after)...", file=sys.stderr)
        with atomic_path(target, mode=0o755) as tmp:
            _run(_compile_command(tc, tmp), "compiling the Pinocchio-CasADi helper failed")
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
        ("boost/archive/binary_iarchive.hpp", "cmeel-boost (pip install pin)"),
    ]
    for header, package in needs:
        if not any((d / header).is_file() for d in tc.include_dirs):
            raise BuildError(f"header {header} not found; install {package}", value=header)
    for lib, package in [("libpinocchio_default.so", "libpinocchio"), ("libboost_serialization.so", "cmeel-boost"),
                         ("libcasadi.so", "casadi")]:
        if not any((d / lib).exists() for d in tc.lib_dirs):
            raise BuildError(f"library {lib} not found; install {package} with pip", value=lib)


def _compile_command(tc: _Toolchain, output: Path) -> list[str]:
    # -O1 compiled faster than -O0 here (less code to emit), and the helper runs in milliseconds.
    cmd = [*tc.cxx, "-std=c++17", "-O1"]
    cmd += [f"-D{d}" for d in tc.defines]
    cmd += [f"-I{d}" for d in tc.include_dirs]
    cmd += [str(_CPP_SOURCE), "-o", str(output)]
    cmd += [f"-L{d}" for d in tc.lib_dirs]
    cmd += ["-lpinocchio_default", "-lboost_serialization", "-lcasadi"]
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
    """Run a command; raise BuildError with the lines of its stderr that matter if it fails.
    Returns stdout."""
    return run_tool(cmd, what, error=BuildError, excerpt=_error_excerpt).stdout


def _error_excerpt(stderr: str, limit: int = 4000) -> str:
    """The lines that say what went wrong; g++'s template errors run to megabytes."""
    lines = [ln for ln in stderr.splitlines() if "error" in ln.lower()] or stderr.splitlines()[-30:]
    text = "\n".join(lines)
    return text if len(text) <= limit else text[:limit] + "\n[...]"


def _sha256(*parts: bytes) -> str:
    h = hashlib.sha256()
    for part in parts:
        # Length prefixes keep ("ab", "c") and ("a", "bc") apart.
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()
