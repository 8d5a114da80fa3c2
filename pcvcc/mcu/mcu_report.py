"""`pcvcc mcu`: each Cortex-M target built, run in QEMU and compared with the host, in one report.

Per target: code of each generated function, the step's stack (-fstack-usage of the generated
chain, and painted: what the call through pcvcc_step really used, the maths library included),
its work memory at the target's sizes, instructions per call (pcvcc.mcu.qemu), an estimated
time at the target's stated clock and CPI, the outputs against the host twin (bit for bit: the
host replays the target's maths results, see firmware_sim/mcu/mcu_libm.h), against CasADi's double
step (the float build's rounding), and the ok-straight closed loop with the target's step and
a double plant.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from pcvcc.codegen.contract import Resolved
from pcvcc.codegen.cross import TARGETS, CrossBuild, cross_build, default_cross_root
from pcvcc.codegen.generate import work_bytes
from pcvcc.config.schema import Config
from pcvcc.mcu import qemu, records

POINTER_BYTES = 4  # Cortex-M: 32-bit pointers and casadi_int (int)


@dataclass
class TargetResult:
    """One target's figures (`json()` has the report's keys)."""

    build: CrossBuild
    figures: dict = field(default_factory=dict)

    def json(self) -> dict:
        return dict(self.figures)


def _bits_equal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a.view(np.uint8).reshape(a.shape[0], -1, a.dtype.itemsize).__eq__(
        b.view(np.uint8).reshape(b.shape[0], -1, b.dtype.itemsize)).all(axis=2)


@dataclass(frozen=True)
class _Counted:
    """A target's build, its run folder and the counted `steps` program's outputs on the states."""

    build: CrossBuild
    work: Path
    states_file: Path
    out: records.StepOutputs
    instructions: np.ndarray


def _build_and_count(config: Config, target: str, states: records.StepStates, root: Path,
                     say: Callable[[str], None], *, fixed_geometry: bool = False) -> _Counted:
    """Build `target` (the fixed-geometry step with `fixed_geometry`), write `states` into its
    run folder and run the counted `steps` program on them in QEMU."""
    say(f"{target}: building" + (" the fixed-geometry step" if fixed_geometry else ""))
    b = cross_build(config, target, root, fixed_geometry=fixed_geometry)
    tgt, prec = b.target, b.target.precision
    work = b.build_dir / "run"
    work.mkdir(parents=True, exist_ok=True)
    states_file = records.write_states(states, work / "states.bin", prec)
    say(f"{target}: the fixed-geometry step on {states.n} states in QEMU ({tgt.machine})" if fixed_geometry
        else f"{target}: {states.n} states in QEMU ({tgt.machine}), counted and traced")
    qemu.run_program(tgt, b.programs["steps"], [str(states_file), str(work / "out.bin"), "-"])
    out = records.read_outputs(work / "out.bin", states.setup.step, prec)
    return _Counted(build=b, work=work, states_file=states_file, out=out,
                    instructions=qemu.instructions(out.ticks, out.overhead_ticks))


def _instruction_figures(ins: np.ndarray) -> dict:
    return dict(instructions_median=float(np.median(ins)), instructions_min=int(ins.min()),
                instructions_max=int(ins.max()))


def _compared(out: records.StepOutputs, host: records.StepOutputs) -> dict:
    """`out` against the host twin's `host`: how many outputs are bit for bit the same."""
    same = _bits_equal(out.raw, host.raw)
    return dict(outputs_compared=int(same.size), outputs_identical=int(same.sum()),
                max_abs_diff=float(np.abs(out.raw.astype(float) - host.raw.astype(float)).max()))


def run_target(config: Config, target: str, states: records.StepStates, root: Path,
               say: Callable[[str], None]) -> TargetResult:
    """Build, run and compare one target (see the module docstring)."""
    run = _build_and_count(config, target, states, root, say)
    b, work, states_file, out = run.build, run.work, run.states_file, run.out
    tgt, prec = b.target, b.target.precision
    step = states.setup.step
    qemu.run_program(tgt, b.programs["steps_trace"], [str(states_file), str(work / "out_trace.bin"),
                                                        str(work / "libm.bin")])
    rc = qemu.run_host(b.programs["host_steps"], [str(states_file), str(work / "host.bin"), str(work / "libm.bin")])
    traced = records.read_outputs(work / "out_trace.bin", step, prec)
    host = records.read_outputs(work / "host.bin", step, prec)
    say(f"{target}: ok-straight closed loop in QEMU")
    qemu.run_program(tgt, b.programs["loop"], ["ok-straight", str(work / "loop.bin")], timeout=900)
    loop = records.read_loop_log(work / "loop.bin")
    fn = Resolved.load(b.gen_dir / f"{b.name}_resolved.json").functions[b.step]
    work_size = work_bytes(fn.to_dict(), dict(pointer=POINTER_BYTES, casadi_int=POINTER_BYTES,
                                              casadi_real=records.DTYPES[prec].itemsize))
    counts = _instruction_figures(run.instructions)
    lo_us, hi_us = (counts["instructions_median"] * c / tgt.clock_hz * 1e6 for c in tgt.cpi)
    diff_vs_double = {k: float(np.abs(out.values[k] - states.outputs[k]).max()) for k in ("omega", "r", "track_err")}
    figures = dict(
        precision=prec, machine=tgt.machine, fpu=tgt.fpu, model=b.name, step=b.step, **counts,
        text_bytes=b.step_text_bytes, functions={k: v for k, v in b.functions.items()},
        stack_bytes=int(out.stack.max()), stack_bytes_static=b.step_stack_bytes, work_bytes=int(work_size),
        **_compared(out, host),
        trace_equals_counted=bool(np.array_equal(out.raw, traced.raw)), libm_misses=bool(rc == 4),
        step_status_nonzero=int(np.count_nonzero(out.status)),
        max_abs_diff_vs_casadi_double=diff_vs_double,
        faults_on_states=int(np.count_nonzero(out.values["fault"])),
        clock_hz=tgt.clock_hz, cpi=list(tgt.cpi), cpi_note=tgt.cpi_note,
        est_time_us=[round(lo_us, 2), round(hi_us, 2)],
        closed_loop_max_track_err=float(loop.track_err.max()), closed_loop_fault_periods=int(np.count_nonzero(loop.fault)),
        closed_loop_periods=int(loop.t.size), checks=list(b.checks))
    return TargetResult(build=b, figures=figures)


def run_fixed(config: Config, generic: TargetResult, states: records.StepStates, root: Path,
              say: Callable[[str], None]) -> dict:
    """The fixed-geometry step (`pcvcc generate --fixed-geometry`) on `generic`'s target: built,
    counted in QEMU on the same states, its outputs compared bit for bit with the generic
    build's host twin (which equals the generic build on the target: `outputs_identical`)."""
    run = _build_and_count(config, generic.build.target.name, states, root, say, fixed_geometry=True)
    b, out = run.build, run.out
    host = records.read_outputs(generic.build.build_dir / "run" / "host.bin", states.setup.step, b.target.precision)
    ops = {name: Resolved.load(d / f"{name}_resolved.json").functions[f].n_operations
           for name, d, f in ((b.name, b.gen_dir, b.step),
                              (generic.build.name, generic.build.gen_dir, generic.build.step))}
    counts = _instruction_figures(run.instructions)
    return dict(model=b.name, step=b.step, step_ops=ops[b.name], generic_step_ops=ops[generic.build.name],
                **counts, generic_instructions_median=generic.figures["instructions_median"],
                instructions_saved=generic.figures["instructions_median"] - counts["instructions_median"],
                text_bytes=b.step_text_bytes, stack_bytes=int(out.stack.max()), stack_bytes_static=b.step_stack_bytes,
                **_compared(out, host),
                step_status_nonzero=int(np.count_nonzero(out.status)), checks=list(b.checks))


def run_mcu(config: Config, targets: list[str] | None = None, root: Path | None = None,
            log: Callable[[str], None] | None = None, *, fixed_geometry: bool = False) -> dict:
    """Every requested target's figures: {"targets": {name: {...}}}; with `fixed_geometry`, each
    target's also under "fixed_geometry" (run_fixed)."""
    say = log or (lambda msg: print(f"pcvcc mcu: {msg}", file=sys.stderr, flush=True))
    root = Path(root) if root is not None else default_cross_root()
    say("recording the ok-straight states (Python backend, step replayed)")
    states = records.record_states(config)
    out = {}
    for target in targets or list(TARGETS):
        result = run_target(config, target, states, root, say)
        out[target] = result.json()
        if fixed_geometry:
            out[target]["fixed_geometry"] = run_fixed(config, result, states, root, say)
    return dict(targets=out, states=states.n, icount_shift=qemu.ICOUNT_SHIFT,
                ticks_per_instruction=qemu.TICKS_PER_INSTRUCTION)


def table(report: dict) -> str:
    """The table of docs/benchmarks.md ("On microcontrollers"), and each target's per-function code and stack."""
    lines = ["| target | precision | code (tracking step) | stack (painted / static) | work | instructions per call "
             "(median, min-max) | est. time | outputs identical to host | closed loop max track err |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, t in report["targets"].items():
        lo, hi = t["est_time_us"]
        lines.append(
            f"| {name} ({t['fpu']}) | {t['precision']} | {t['text_bytes'] / 1024:.1f} KB | {t['stack_bytes']} B / "
            f"{t['stack_bytes_static']} B | {t['work_bytes']} B | {t['instructions_median']:.0f} "
            f"({t['instructions_min']}-{t['instructions_max']}) | {lo:.1f}-{hi:.1f} us at {t['clock_hz'] / 1e6:.0f} MHz, "
            f"CPI {t['cpi'][0]}-{t['cpi'][1]} | {t['outputs_identical']}/{t['outputs_compared']} | "
            f"{t['closed_loop_max_track_err']:.2e} m |")
    lines.append("")
    for name, t in report["targets"].items():
        lines.append(f"{name}: generated functions of {t['model']} (text bytes, stack bytes; * = reached by {t['step']})")
        for f, v in t["functions"].items():
            if v["text_bytes"] >= 64 or v["reachable"]:
                lines.append(f"  {'*' if v['reachable'] else ' '} {f:40s} {v['text_bytes']:7d} {v['stack_bytes']:6d}")
        d = t["max_abs_diff_vs_casadi_double"]
        lines.append(f"  against CasADi's double step: omega {d['omega']:.2e} rad/s, r {d['r']:.2e} m; "
                     f"CPI: {t['cpi_note']}")
    for name, t in report["targets"].items():
        if "fixed_geometry" in t:
            fx = t["fixed_geometry"]
            lines.append(f"{name}: fixed-geometry step {fx['model']}: {fx['step_ops']} operations (generic "
                         f"{fx['generic_step_ops']}), {fx['instructions_median']:.0f} instructions per call (generic "
                         f"{fx['generic_instructions_median']:.0f}), stack {fx['stack_bytes']} B, outputs identical to "
                         f"the generic host twin {fx['outputs_identical']}/{fx['outputs_compared']}")
    lines.append(f"instructions: QEMU -icount shift={report['icount_shift']}, SysTick at 25 MHz: "
                 f"{report['ticks_per_instruction']:g} ticks per instruction, +-1 instruction; {report['states']} states")
    return "\n".join(lines)
