"""One bench run: every measurement on the same states, in one process, into one Report."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from pcvcc.bench import c_step, cpp_pipeline, pink_ik, qp, qp_solvers, tasks
from pcvcc.bench.report import Report, Row, fastest_qp
from pcvcc.bench.states import TASK, sample_states
from pcvcc.bench.timing import stats
from pcvcc.config.schema import Config
from pcvcc.errors import PcvccError

STEP_TOL = 1e-12  # the compiled step against CasADi's on the same inputs [rad/s]


@dataclass(frozen=True)
class BenchOptions:
    """What one run measures and how much.

    Attributes:
        quick: a shorter run of the same measurements.
        root: the bench's folder: generated/ and build/ of the config go there.
        seed: the quick window's seed.
        k_e: Eq. 12's position-error gain in v [1/s].
        kappa: use the criterion's kappa in Eq. 12 (False: kappa = 0).
    """

    quick: bool = False
    root: Path = Path("build/bench")
    seed: int = 6
    k_e: float = qp.DEFAULT_K_E
    kappa: bool = True

    @property
    def window(self) -> int | None:
        return 500 if self.quick else None

    @property
    def c_calls(self) -> int:
        return 20_000 if self.quick else 500_000

    @property
    def qp_c_calls(self) -> int:
        return 2_000 if self.quick else 50_000

    @property
    def callgrind_calls(self) -> int:
        return 200 if self.quick else 2_000


def machine_info() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return dict(cpu=cpu, cpus=os.cpu_count(), system=platform.platform(), python=platform.python_version(),
                compiler=_compiler_version(), load_before=[round(x, 2) for x in os.getloadavg()])


def _compiler_version() -> str | None:
    cc = os.environ.get("CC", "cc")
    try:
        done = subprocess.run([cc, "--version"], capture_output=True, text=True, check=False)
    except OSError:
        return None
    return done.stdout.splitlines()[0] if done.returncode == 0 and done.stdout else None


def _casadi_step_row(states, track_err: float) -> Row:
    step = states.setup.step
    blocks = states.inputs()
    args = [[block[i] for block in blocks] for i in range(states.n)]
    i_omega = step.index_out("omega")
    ns = np.zeros(states.n, dtype=np.int64)
    omega = np.zeros_like(states.omega)
    clock = time.perf_counter_ns
    for i in range(states.n):
        t0 = clock()
        out = step(*args[i])
        t1 = clock()
        ns[i] = t1 - t0
        omega[i] = np.asarray(out[i_omega]).ravel()
    err = np.abs(omega - states.omega).max(axis=1)
    st = stats(ns)
    return Row("step as a CasADi Function", "step", "Python clock", st.median, st.p99, st.n, states.n,
               int(np.count_nonzero(err > STEP_TOL)), float(err.max()), track_err,
               "setup.step(...) with numpy inputs; checked against the run's logged omega")


def _solver_rows(run: qp_solvers.SolverRun, errors: np.ndarray) -> list[Row]:
    wrong = int(np.count_nonzero(~(errors <= qp.ANSWER_TOL) | ~run.reported_ok))
    failed = int(np.count_nonzero(~run.reported_ok))
    note = f"{run.package}; {run.how}"
    if failed:
        note += f"; reported failure on {failed} states"
    rows = []
    st = stats(run.ns)
    rows.append(Row(run.name, "qp", "Python clock", st.median, st.p99, st.n, len(errors), wrong,
                    float(np.nanmax(errors)) if np.isfinite(errors).any() else None, None, note))
    if run.internal_ns is not None:
        st = stats(run.internal_ns)
        rows.append(Row(run.name, "qp", "own timer", st.median, st.p99, st.n, len(errors), wrong,
                        rows[0].max_err, None, "the solver's own timing of its C/C++ code, same solves"))
    return rows


def run_bench(config: Config, options: BenchOptions, log: Callable[[str], None] | None = None) -> Report:
    """Measure everything on the same states; progress goes to `log` (default: stderr)."""
    say = log or (lambda msg: print(f"pcvcc bench: {msg}", file=sys.stderr, flush=True))
    machine = machine_info()
    root = Path(options.root).resolve()
    work = root / "work"
    work.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    if machine["load_before"][0] > 0.5:
        notes.append(f"the machine was busy when the bench started (load average {machine['load_before'][0]}): "
                     f"timings may be noisy")

    say(f"states: {TASK} with the Python backend ({'quick window' if options.quick else 'whole task'})")
    states = sample_states(config, window=options.window, seed=options.seed)
    rows_span = f"rows {states.rows[0]}..{states.rows[-1]} (t = {states.t[0]:g} .. {states.t[-1]:g} s)"
    say(f"{states.n} states, {rows_span}")

    say("generating and building the config's C and the timing programs")
    model = c_step.prepare(states, root)

    say("whole task in the C harness")
    c_task = tasks.c_harness_task(states, model)
    py_task = tasks.python_task(states)
    c_track = float(c_task.log.col("track_err")[states.rows].max())
    py_track = float(py_task.log.col("track_err")[states.rows].max())

    say(f"generated step in C: {options.c_calls} calls")
    step = c_step.time_step(states, model, calls=options.c_calls, warmup=1000,
                            callgrind_calls=options.callgrind_calls, work=work)
    st = step["step_ns"]
    step_note = (f"{step['function']}: {step['n_instructions']} SX instructions ({step['n_operations']} operations), "
                 f"-O2; per-call clock reads cost {step['clock_ns']['median']} ns (not subtracted)")
    if step.get("faults"):
        step_note += f"; the step flagged a fault on {step['faults']} states"
    rows = [Row("generated step (C)", "step", "C clock", st["median"], st["p99"], st["n"], states.n,
                int(step["max_abs_diff_vs_casadi"] > STEP_TOL), step["max_abs_diff_vs_casadi"], c_track, step_note)]

    say(f"step as a CasADi Function from Python: {states.n} calls")
    rows.append(_casadi_step_row(states, py_track))

    say("Eq. 12 at every state and its reference solutions")
    qps = qp.build_qp_set(states, k_e=options.k_e, with_kappa=options.kappa)
    ref = qp.reference(qps)
    if not ref.certified.all():
        notes.append(f"no certified reference on {int((~ref.certified).sum())} states: their answers count as wrong")
    active = int(np.count_nonzero(ref.n_active > 0))
    notes.append(f"Eq. 12 as timed: min 1/2 w'w - kappa'w s.t. K w = r_p' + k_e (r_p - r), k_e = {qps.k_e:g} 1/s, "
                 f"kappa from {qps.kappa_from}, |w| <= bounds; a bound is active at the reference on {active} of "
                 f"{qps.n_states} states; reference: exact dual semismooth Newton, KKT to {qp.KKT_TOL:g}")

    runs = qp_solvers.run_solvers(qps, say)
    by_solver: dict[str, list[Row]] = {}
    for run in runs:
        if isinstance(run, qp_solvers.Missing):
            rows.append(Row(run.name, "qp", "-", note=f"{run.package}: {run.reason}"))
            continue
        solver_rows = _solver_rows(run, qp.answer_errors(run.x, ref))
        by_solver[run.name] = solver_rows
        rows.extend(solver_rows)

    say("qrqp generated to C")
    for warm in (False, True):
        name = f"qrqp generated C ({'warm' if warm else 'cold'})"
        try:
            res = c_step.time_qrqp_c(qps, model, calls=options.qp_c_calls, warmup=100,
                                     callgrind_calls=options.callgrind_calls, work=work, warm=warm)
        except PcvccError as exc:
            rows.append(Row(name, "qp", "-", note=f"did not work: {exc}"))
            continue
        errors = qp.answer_errors(res["x"], ref)
        wrong = int(np.count_nonzero(~(errors <= qp.ANSWER_TOL)))
        q_ns = res["qp_ns"]
        cg = res.get("callgrind_instructions_per_call")
        size = res.get("object_size")
        note = (f"casadi {c_step.ca.__version__} qrqp, CodeGenerator with the project's options, -O2"
                + (f"; {cg:.0f} instructions per solve (callgrind)" if cg else "")
                + (f"; text {size['text']} B" if size else "")
                + ("; x0 and multipliers from the previous solve" if warm else "; x0 = 0"))
        row = Row(name, "qp", "C clock", q_ns["median"], q_ns["p99"], q_ns["n"], len(errors), wrong,
                  float(np.nanmax(errors)), None, note)
        row.instructions = cg
        rows.append(row)
        by_solver.setdefault("qrqp (Python)", []).append(row)

    instructions = {"generated step (C)": step.get("callgrind_instructions_per_call")}
    for r in rows:
        if r.name.startswith("qrqp generated C") and r.timed_by == "C clock":
            instructions[r.name] = r.instructions
    if "daqp" in by_solver and not options.quick:
        say("daqp's C under callgrind")
        daqp_count = qp_solvers.daqp_callgrind(qps, work, options.callgrind_calls // 10, c_step.callgrind_per_call)
        instructions["daqp (daqp_quadprog, called from Python)"] = daqp_count
        say("the C++ pipeline's kinematics (Pinocchio, both arms) under callgrind")
        try:
            kin = cpp_pipeline.kinematics_instructions(states, work, options.callgrind_calls,
                                                       c_step.callgrind_per_call)
        except PcvccError as exc:  # reported: the rest of the bench still stands
            notes.append(f"the C++ pipeline's kinematics did not run: {exc}")
            kin = None
        if kin is not None and daqp_count is not None:
            instructions["C++ pipeline: Pinocchio kinematics + Jacobians, both arms"] = kin
            instructions["C++ pipeline: kinematics + daqp on Eq. 12"] = kin + daqp_count

    best = fastest_qp(rows)
    loop_solvers = [name for name, rs in by_solver.items() if all(r.correct for r in rs)]
    if options.quick and best is not None:
        loop_solvers = [name for name, rs in by_solver.items() if best in rs]
    for name in loop_solvers:
        say(f"closed loop driven by {name} over {states.n} periods")
        loop = tasks.qp_closed_loop(states, qps, name)
        for r in by_solver[name]:
            r.track_err = loop.max_track_err
        if loop.wrong or loop.failed:
            notes.append(f"closed loop with {name}: {loop.wrong} answers off the reference, {loop.failed} reported "
                         f"failures")
    if best is not None and best.track_err is None:
        notes.append(f"{best.name} ({best.timed_by}) drove no closed loop")

    reason = pink_ik.available()
    if reason is not None:
        rows.append(Row("pink (both arms)", "ik", "-", note=reason))
    else:
        say(f"pink: {states.n} solves and a closed loop")
        pk = pink_ik.run_open_loop(states, qps.hi)
        loop_err = pink_ik.run_closed_loop(states, qps.hi)
        checked = int(np.count_nonzero(~pk.limit_active))
        wrong = int(np.count_nonzero(~(pk.errors[~pk.limit_active] <= qp.ANSWER_TOL)))
        s_pk = stats(pk.ns)
        rows.append(Row("pink (both arms)", "ik", "Python clock", s_pk.median, s_pk.p99, s_pk.n, checked, wrong,
                        float(np.nanmax(pk.errors)) if checked else None, float(loop_err.max()),
                        f"{pink_ik.version()}; 12 joint rates, platform frozen (pink has no nonholonomic base), "
                        f"position tasks for both hands to r_p(t + h), checked against pink's own QP in closed "
                        f"form; model check {pink_ik.check_model(states):.1e} m"))
        if wrong:
            notes.append(f"pink's answers are off the exact solution of its own QP by up to "
                         f"{np.nanmax(pk.errors):.1e} rad/s ({np.nanmax(pk.relative):.1e} relative), {wrong} of "
                         f"{checked} states past {qp.ANSWER_TOL:g}: daqp regularises pink's nearly singular Hessian "
                         f"(J'J + {pink_ik.DAMPING:g} I); with eps_prox = 0 daqp finds no solution at all")

    rows.append(Row(f"{TASK} 10 s, C harness", "task", "wall", c_task.wall_s * 1e9, track_err=c_task.max_track_err,
                    n=1, note=c_task.note))
    rows.append(Row(f"{TASK} 10 s, Python backend", "task", "wall", py_task.wall_s * 1e9,
                    track_err=py_task.max_track_err, n=1, note=py_task.note))
    if options.quick:
        fmu = tasks.TaskRun("fmu", None, None, "not run with --quick")
    else:
        say("whole task as an FMU")
        try:
            fmu = tasks.fmu_task(states, model)
        except PcvccError as exc:  # reported in the table: the rest of the bench still stands
            fmu = tasks.TaskRun("fmu", None, None, f"failed: {exc}")
    rows.append(Row(f"{TASK} 10 s, FMU", "task", "wall" if fmu.wall_s is not None else "-",
                    None if fmu.wall_s is None else fmu.wall_s * 1e9, track_err=fmu.max_track_err, n=int(fmu.wall_s is not None),
                    note=fmu.note))

    machine["load_after"] = [round(x, 2) for x in os.getloadavg()]
    step_info = {k: v for k, v in step.items() if k not in ("model",)}
    settings = dict(quick=options.quick, task=TASK, states=states.n, rows=[int(states.rows[0]), int(states.rows[-1])],
                    seed=options.seed, c_calls=options.c_calls, qp_c_calls=options.qp_c_calls,
                    callgrind_calls=options.callgrind_calls, k_e=qps.k_e, kappa=qps.kappa_from,
                    answer_tol=qp.ANSWER_TOL, solver_tol=qp_solvers.TOL, root=str(root),
                    python_step_ops=states.setup.step.n_instructions())
    if step_info["n_instructions"] != states.setup.step.n_instructions():
        notes.append(f"the generated step has {step_info['n_instructions']} SX instructions, setup.step "
                     f"{states.setup.step.n_instructions()}")
    return Report(rows=rows, step=step_info, machine=machine, settings=settings, notes=notes,
                  instructions=instructions)
