"""The pipeline a C++ user would build instead of pcvcc's step: Pinocchio's C++ numeric
kinematics and Jacobians of both arms (model/cpp/bench_kinematics.cpp), then daqp on Eq. 12.

Both halves are counted by callgrind in instructions per call, on the bench's states: the
kinematics in the small C++ program (compiled once per machine against the pip wheels' headers,
like the Pinocchio-CasADi helper, and cached), daqp's C entry point as the bench already counts
it. Their sum is the pipeline's count, set beside the generated step's (which does the
kinematics, the criterion and the solve in one straight-line function).
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

from pcvcc.bench.states import BenchStates
from pcvcc.errors import BuildError
from pcvcc.files import atomic_path
from pcvcc.locations import cache_dir
from pcvcc.model import cpp_helper
from pcvcc.model.urdf import arm_model
from pcvcc.tools import run_tool

SOURCE = Path(cpp_helper.__file__).resolve().parent / "cpp" / "bench_kinematics.cpp"
FUNCTION = "pcvcc_bench_kinematics"


def program() -> Path:
    """The compiled bench_kinematics, built on first use (about a minute) and cached."""
    tc = cpp_helper._toolchain()
    key = hashlib.sha256(SOURCE.read_bytes() + repr(tc).encode()).hexdigest()[:16]
    target = cache_dir() / f"bench_kinematics-{key}"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    print("pcvcc bench: building the C++ kinematics pipeline (first use, about a minute)...", file=sys.stderr)
    with atomic_path(target, mode=0o755) as tmp:
        cmd = [*tc.cxx, "-std=c++17", "-O2", "-DNDEBUG", *[f"-D{d}" for d in tc.defines],
               *[f"-I{d}" for d in tc.include_dirs], str(SOURCE), "-o", str(tmp),
               *[f"-L{d}" for d in tc.lib_dirs], "-lpinocchio_default", "-lboost_serialization",
               *[f"-Wl,-rpath,{d}" for d in tc.lib_dirs]]
        run_tool(cmd, "compiling bench_kinematics failed", error=BuildError, excerpt=cpp_helper._error_excerpt)
    return target


def kinematics_instructions(states: BenchStates, work: Path, calls: int, callgrind_per_call) -> float | None:
    """Instructions per call of both arms' C++ kinematics (callgrind), or None without valgrind."""
    config = states.setup.config
    m = config.m
    joints = np.ascontiguousarray(states.q[:, 5:5 + 2 * m], dtype="<f8")
    path = Path(work) / "arm_joints.f64"
    joints.tofile(path)
    exe = program()
    arms = []
    for side, arm in (("left", config.left), ("right", config.right)):
        chain = arm_model(arm)   # the chain the step is built from
        model = Path(work) / f"arm_{side}.bin"
        model.write_bytes(chain.binary())
        arms += [str(model), str(chain.frame_id)]
    cmd = [str(exe), *arms, str(path), str(calls)]
    run_tool(cmd, "bench_kinematics failed", error=BuildError)
    return callgrind_per_call(cmd, FUNCTION, calls)
