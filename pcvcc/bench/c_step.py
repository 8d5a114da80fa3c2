"""The generated step in C, and CasADi's qrqp code-generated to C, timed by small C programs.

The config's C is generated into a private folder of the bench (the checkout's generated/ is
left alone) and built by the product's own build (pcvcc.codegen.build, firmware_sim/Makefile's
bench targets) like the harness: the same objects, the same flags. firmware_sim/bench/bench_step.c
times the tracking step per call over the states, firmware_sim/bench/bench_qp.c the generated
qrqp per solve over Eq. 12 at the same states. Where
valgrind is installed, callgrind counts the instructions inside the timed function per call:
unlike a time, that count is repeatable.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from pcvcc.bench.qp import QPSet
from pcvcc.bench.qp_solvers import qrqp_solver
from pcvcc.bench.states import BenchStates
from pcvcc.codegen.build import BuildResult, build
from pcvcc.codegen.emit import CASADI_OPTIONS
from pcvcc.codegen.generate import GenerateReport, generate
from pcvcc.errors import PcvccError
from pcvcc.tools import run_tool

QRQP_NAME = "bench_qrqp"


@dataclass(frozen=True)
class BenchModel:
    """The bench's generated and built model.

    Attributes:
        report: what generation wrote (operation counts, work sizes).
        build: the harness, library and step timing program.
        generated_root: the folder of the bench's generated model folders.
        build_root: the folder of its build folders.
    """

    report: GenerateReport
    build: BuildResult
    generated_root: Path
    build_root: Path

    @property
    def bench_step(self) -> Path:
        """The step timing program (firmware_sim/bench/bench_step.c)."""
        return self.build.program("bench_step")


def prepare(states: BenchStates, root: Path) -> BenchModel:
    """Generate the config's C into root/generated, build it and the step timing program into root/build."""
    config = states.setup.config
    report = generate(config, root / "generated")
    result = build(report.out_dir, root / "build" / config.name, name=config.name, targets=("bench",))
    return BenchModel(report=report, build=result, generated_root=root / "generated", build_root=root / "build")


def _run_json(cmd: list[str]) -> dict:
    return json.loads(run_tool(cmd, f"{Path(cmd[0]).name} failed: {' '.join(cmd)}").stdout)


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


def time_step(states: BenchStates, model: BenchModel, *, calls: int, warmup: int, callgrind_calls: int,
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


def time_qrqp_c(qps: QPSet, model: BenchModel, *, calls: int, warmup: int, callgrind_calls: int, work: Path,
                warm: bool = False) -> dict:
    """Generate qrqp to C, build bench_qp, time it on every QP and return its answers too.

    Returns:
        The program's JSON, with "x" (N x n) the solutions and callgrind's count per solve.
    """
    qp_dir = model.build.build_dir / "qrqp"
    generate_qrqp(qps, qp_dir)
    program = build(model.build.gen_dir, model.build.build_dir, name=model.build.name, targets=("bench-qp",),
                    variables=dict(QP_DIR=str(qp_dir))).program("bench_qp")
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
