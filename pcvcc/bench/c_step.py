"""The generated step in C, and CasADi's qrqp code-generated to C, timed by small C programs.

The config's C is generated into a private folder of the bench (the checkout's generated/ is
left alone) and built by firmware_sim/Makefile like the harness: the same objects, the same
flags. firmware_sim/bench_step.c times the tracking step per call over the states,
firmware_sim/bench_qp.c the generated qrqp per solve over Eq. 12 at the same states. Where
valgrind is installed, callgrind counts the instructions inside the timed function per call:
unlike a time, that count is repeatable.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..codegen.build import BuildResult, build, firmware_dir
from ..codegen.emit import CASADI_OPTIONS
from ..codegen.generate import GenerateReport, generate
from ..errors import BuildError, PcvccError
from .qp import QPSet
from .solvers import qrqp_solver
from .states import BenchStates

QRQP_NAME = "bench_qrqp"


@dataclass(frozen=True)
class CModel:
    """The bench's generated and built model.

    Attributes:
        report: what generation wrote (operation counts, work sizes).
        build: the harness and library build.
        bench_step: the step timing program.
    """

    report: GenerateReport
    build: BuildResult
    bench_step: Path


def _make(build: BuildResult, gen_dir: Path, target: str, fresh: tuple[str, ...], **variables: str) -> None:
    """make `target` of firmware_sim/Makefile; the files in `fresh` (in the build folder) are
    removed first, so that they are rebuilt from the current sources whatever their timestamps
    (build() keeps the generated objects right by a digest; these are not in it)."""
    for name in fresh:
        (build.build_dir / name).unlink(missing_ok=True)
    make = shutil.which("make")
    if make is None:
        raise BuildError("`make` not found on PATH; it drives the firmware build (firmware_sim/Makefile)")
    cmd = [make, "--no-print-directory", "-f", str(firmware_dir() / "Makefile"), f"MODEL={build.name}",
           f"GEN_DIR={gen_dir}", f"BUILD_DIR={build.build_dir}", target] + [f"{k}={v}" for k, v in variables.items()]
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    done = subprocess.run(cmd, capture_output=True, text=True, check=False, env=env)
    if done.returncode != 0:
        raise BuildError(f"building {target} failed (make exit status {done.returncode}):\n"
                         f"{done.stderr.strip() or done.stdout.strip()}", value=" ".join(cmd))


def prepare(states: BenchStates, root: Path) -> CModel:
    """Generate the config's C into root/generated, build it and the step timing program into root/build."""
    config = states.setup.config
    report = generate(config, root / "generated")
    result = build(report.out_dir, root / "build" / config.name, name=config.name)
    _make(result, report.out_dir, "bench", ("bench_step.o", f"{config.name}_bench_step"))
    return CModel(report=report, build=result, bench_step=result.build_dir / f"{config.name}_bench_step")


def _run_json(cmd: list[str]) -> dict:
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise PcvccError(f"cannot run {cmd[0]}: {exc}") from exc
    if done.returncode != 0:
        raise PcvccError(f"{Path(cmd[0]).name} failed (exit status {done.returncode}): {' '.join(cmd)}\n"
                         f"{done.stderr.strip()}")
    return json.loads(done.stdout)


def callgrind_per_call(cmd: list[str], function: str, calls: int) -> float | None:
    """Instructions executed inside `function` per call, by callgrind; None without valgrind.

    `cmd` must make exactly `calls` calls of `function` (no warm-up calls).
    """
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        return None
    with tempfile.TemporaryDirectory(prefix="pcvcc-callgrind-") as tmp:
        out = Path(tmp) / "callgrind.out"
        full = [valgrind, "--tool=callgrind", f"--callgrind-out-file={out}", f"--toggle-collect={function}",
                "--dump-instr=no"] + cmd
        done = subprocess.run(full, capture_output=True, text=True, check=False)
        if done.returncode != 0 or not out.is_file():
            raise PcvccError(f"callgrind failed (exit status {done.returncode}): {' '.join(full)}\n"
                             f"{done.stderr.strip()[-2000:]}")
        match = re.search(r"^(?:summary|totals):\s*(\d+)", out.read_text(), re.MULTILINE)
    if match is None:
        raise PcvccError("callgrind wrote no instruction total")
    return int(match.group(1)) / calls


def object_size(path: Path) -> dict | None:
    """text, data and bss of an object file [bytes] (binutils `size`), or None without it."""
    size = shutil.which("size")
    if size is None or not path.is_file():
        return None
    done = subprocess.run([size, str(path)], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        return None
    text, data, bss = (int(v) for v in done.stdout.splitlines()[1].split()[:3])
    return dict(text=text, data=data, bss=bss, file=path.name)


def time_step(states: BenchStates, model: CModel, *, calls: int, warmup: int, callgrind_calls: int,
              work: Path) -> dict:
    """Time the compiled step on the states; check its omega against CasADi's on every state."""
    records = states.write_step_records(work / "states.f64")
    omega_path = work / "omega_c.f64"
    step = states.setup.step
    layout = ["--inputs", ",".join(str(step.nnz_in(i)) for i in range(step.n_in())),
              "--outputs", ",".join(str(step.nnz_out(i)) for i in range(step.n_out()))]
    result = _run_json([str(model.bench_step), "--states", str(records), "--calls", str(calls),
                        "--warmup", str(warmup), "--omega", str(omega_path)] + layout)
    if result["record_doubles"] != states.step_records().shape[1] or result["states"] != states.n:
        raise PcvccError(f"{model.bench_step.name} read {result['states']} states of {result['record_doubles']} "
                         f"doubles; the bench wrote {states.n} of {states.step_records().shape[1]}")
    omega_c = np.fromfile(omega_path, dtype=float).reshape(states.n, -1)
    outputs = states.step_outputs()
    result["max_abs_diff_vs_casadi"] = float(np.abs(omega_c - outputs["omega"]).max())
    result["faults"] = int(np.count_nonzero(outputs["fault"])) if "fault" in outputs else None
    result["max_abs_diff_vs_log"] = float(np.abs(omega_c - states.omega).max())
    step_fn = model.report.step
    result["callgrind_instructions_per_call"] = callgrind_per_call(
        [str(model.bench_step), "--states", str(records), "--calls", str(callgrind_calls), "--warmup", "0"] + layout,
        step_fn, callgrind_calls)
    fn = model.report.functions[step_fn]
    result.update(function=step_fn, n_instructions=fn["n_instructions"], n_operations=fn["n_operations"],
                  work_bytes=fn["work_bytes"], sz_w=fn["sz_w"], sz_iw=fn["sz_iw"],
                  object_size=object_size(model.build.build_dir / f"{model.build.name}_controller.o"))
    return result


def qp_records(qps: QPSet) -> np.ndarray:
    """Per state, the nonzeros of qrqp's inputs h, g, a, lba, uba, lbx, ubx (bench_qp.c's layout)."""
    h = np.ones(qps.n)
    rows = [np.concatenate([h, qps.c[i], qps.K_nonzeros(i), qps.v[i], qps.v[i], qps.lo, qps.hi])
            for i in range(qps.n_states)]
    return np.ascontiguousarray(rows, dtype="<f8")


def generate_qrqp(qps: QPSet, folder: Path) -> None:
    """Write bench_qrqp.c/.h: CasADi's qrqp for Eq. 12's sparsity, with the project's codegen options."""
    folder.mkdir(parents=True, exist_ok=True)
    gen = ca.CodeGenerator(f"{QRQP_NAME}.c", dict(CASADI_OPTIONS, verbose=False))
    gen.add(qrqp_solver(qps, QRQP_NAME))
    gen.generate(str(folder) + "/")


def time_qrqp_c(qps: QPSet, model: CModel, *, calls: int, warmup: int, callgrind_calls: int, work: Path,
                warm: bool = False) -> dict:
    """Generate qrqp to C, build bench_qp, time it on every QP and return its answers too.

    Returns:
        The program's JSON, with "x" (N x n) the solutions and callgrind's count per solve.
    """
    qp_dir = model.build.build_dir / "qrqp"
    generate_qrqp(qps, qp_dir)
    _make(model.build, model.report.out_dir, "bench-qp",
          ("bench_qp.o", f"{QRQP_NAME}.o", f"{model.build.name}_bench_qp"), QP_DIR=str(qp_dir))
    program = model.build.build_dir / f"{model.build.name}_bench_qp"
    path = work / "qps.f64"
    qp_records(qps).tofile(path)
    x_path = work / "x_qrqp.f64"
    flags = ["--warm"] if warm else []
    result = _run_json([str(program), "--qps", str(path), "--calls", str(calls), "--warmup", str(warmup),
                        "--x", str(x_path)] + flags)
    result["x"] = np.fromfile(x_path, dtype=float).reshape(qps.n_states, qps.n)
    result["callgrind_instructions_per_call"] = callgrind_per_call(
        [str(program), "--qps", str(path), "--calls", str(callgrind_calls), "--warmup", "0"] + flags,
        QRQP_NAME, callgrind_calls)
    result["object_size"] = object_size(model.build.build_dir / f"{QRQP_NAME}.o")
    return result
