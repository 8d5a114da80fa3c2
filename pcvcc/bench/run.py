"""One bench run: every measurement on the same states, in one process, into one Report."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from pcvcc.bench import c_step, cpp_pipeline, path_cost, pink_ik, qp, qp_solvers, tasks
from pcvcc.bench.report import Report, Row, fastest_qp
from pcvcc.bench.states import TASK, BenchStates, sample_states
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


@dataclass
class _Bench:
    """What every measurement of one run shares: the states, the built model, the options, the
    scratch folder, the progress line and the report's notes (appended to)."""

    states: BenchStates
    model: c_step.BenchModel
    options: BenchOptions
    work: Path
    say: Callable[[str], None]
    notes: list[str] = field(default_factory=list)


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
    say(f"{states.n} states, rows {states.rows[0]}..{states.rows[-1]} (t = {states.t[0]:g} .. {states.t[-1]:g} s)")
    say("generating and building the config's C and the timing programs")
    bench = _Bench(states, c_step.prepare(states, root), options, work, say, notes)

    say("whole task in the C harness")
    c_task = tasks.c_harness_task(states, bench.model)
    py_task = tasks.python_task(states)
    step_row, step = _step_row(bench, float(c_task.log.col("track_err")[states.rows].max()))
    say(f"step as a CasADi Function from Python: {states.n} calls")
    rows = [step_row, _casadi_step_row(states, float(py_task.log.col("track_err")[states.rows].max()))]

    say("Eq. 12 at every state and its reference solutions")
    qps = qp.build_qp_set(states, k_e=options.k_e, with_kappa=options.kappa)
    ref = qp.reference(qps)
    _note_qp_set(bench, qps, ref)
    by_solver = _qp_rows(bench, qps, ref, rows)
    say("qrqp generated to C")
    for warm in (False, True):
        row = _qrqp_c_row(bench, qps, ref, warm)
        rows.append(row)
        if row.timed_by == "C clock":
            by_solver.setdefault("qrqp (Python)", []).append(row)
    instructions = _instructions(bench, step, rows, by_solver, qps)
    instructions.update(_path_instructions(bench, root))
    _closed_loops(bench, qps, rows, by_solver)
    rows.append(_pink_row(bench, qps))
    rows += _task_rows(bench, c_task, py_task)

    machine["load_after"] = [round(x, 2) for x in os.getloadavg()]
    step_info = {k: v for k, v in step.items() if k not in ("model",)}
    if step_info["n_instructions"] != states.setup.step.n_instructions():
        notes.append(f"the generated step has {step_info['n_instructions']} SX instructions, setup.step "
                     f"{states.setup.step.n_instructions()}")
    return Report(rows=rows, step=step_info, machine=machine, settings=_settings(bench, qps, root), notes=notes,
                  instructions=instructions)


def _step_row(bench: _Bench, c_track: float) -> tuple[Row, dict]:
    """The generated step timed in C (and counted under callgrind), checked against CasADi's."""
    states, options = bench.states, bench.options
    bench.say(f"generated step in C: {options.c_calls} calls")
    step = c_step.time_step(states, bench.model, calls=options.c_calls, warmup=1000,
                            callgrind_calls=options.callgrind_calls, work=bench.work)
    st = step["step_ns"]
    note = (f"{step['function']}: {step['n_instructions']} SX instructions ({step['n_operations']} operations), "
            f"-O2; per-call clock reads cost {step['clock_ns']['median']} ns (not subtracted)")
    if step.get("faults"):
        note += f"; the step flagged a fault on {step['faults']} states"
    row = Row("generated step (C)", "step", "C clock", st["median"], st["p99"], st["n"], states.n,
              int(step["max_abs_diff_vs_casadi"] > STEP_TOL), step["max_abs_diff_vs_casadi"], c_track, note)
    return row, step


def _note_qp_set(bench: _Bench, qps: qp.QPSet, ref: qp.Reference) -> None:
    if not ref.certified.all():
        bench.notes.append(f"no certified reference on {int((~ref.certified).sum())} states: their answers count "
                           f"as wrong")
    active = int(np.count_nonzero(ref.n_active > 0))
    bench.notes.append(
        f"Eq. 12 as timed: min 1/2 w'w - kappa'w s.t. K w = r_p' + k_e (r_p - r), k_e = {qps.k_e:g} 1/s, "
        f"kappa from {qps.kappa_from}, |w| <= bounds; a bound is active at the reference on {active} of "
        f"{qps.n_states} states; reference: exact dual semismooth Newton, KKT to {qp.KKT_TOL:g}")


def _qp_rows(bench: _Bench, qps: qp.QPSet, ref: qp.Reference, rows: list[Row]) -> dict[str, list[Row]]:
    """Each installed QP solver's rows (appended to `rows`), by solver; a missing one's row says why."""
    by_solver: dict[str, list[Row]] = {}
    for run in qp_solvers.run_solvers(qps, bench.say):
        if isinstance(run, qp_solvers.Missing):
            rows.append(Row(run.name, "qp", "-", note=f"{run.package}: {run.reason}"))
            continue
        solver_rows = _solver_rows(run, qp.answer_errors(run.x, ref))
        by_solver[run.name] = solver_rows
        rows.extend(solver_rows)
    return by_solver


def _qrqp_c_row(bench: _Bench, qps: qp.QPSet, ref: qp.Reference, warm: bool) -> Row:
    """CasADi's qrqp generated to C and timed, cold (x0 = 0) or warm."""
    name = f"qrqp generated C ({'warm' if warm else 'cold'})"
    options = bench.options
    try:
        res = c_step.time_qrqp_c(qps, bench.model, calls=options.qp_c_calls, warmup=100,
                                 callgrind_calls=options.callgrind_calls, work=bench.work, warm=warm)
    except PcvccError as exc:
        return Row(name, "qp", "-", note=f"did not work: {exc}")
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
    return row


def _instructions(bench: _Bench, step: dict, rows: list[Row], by_solver: dict[str, list[Row]],
                  qps: qp.QPSet) -> dict:
    """Instructions per call under callgrind: the step, qrqp's C, and (not --quick) daqp's C and the
    C++ pipeline's kinematics."""
    instructions = {"generated step (C)": step.get("callgrind_instructions_per_call")}
    for r in rows:
        if r.name.startswith("qrqp generated C") and r.timed_by == "C clock":
            instructions[r.name] = r.instructions
    if "daqp" not in by_solver or bench.options.quick:
        return instructions
    calls = bench.options.callgrind_calls
    bench.say("daqp's C under callgrind")
    daqp_count = qp_solvers.daqp_callgrind(qps, bench.work, calls // 10, c_step.callgrind_per_call)
    instructions["daqp (daqp_quadprog, called from Python)"] = daqp_count
    bench.say("the C++ pipeline's kinematics (Pinocchio, both arms) under callgrind")
    try:
        kin = cpp_pipeline.kinematics_instructions(bench.states, bench.work, calls, c_step.callgrind_per_call)
    except PcvccError as exc:  # reported: the rest of the bench still stands
        bench.notes.append(f"the C++ pipeline's kinematics did not run: {exc}")
        kin = None
    if kin is not None and daqp_count is not None:
        instructions["C++ pipeline: Pinocchio kinematics + Jacobians, both arms"] = kin
        instructions["C++ pipeline: kinematics + daqp on Eq. 12"] = kin + daqp_count
    return instructions


def _path_instructions(bench: _Bench, root: Path) -> dict:
    """Instructions per evaluation of a desired path under callgrind: the carry's waypoints and
    its 900-segment recording (pcvcc.bench.path_cost); a failure is a note, the rest stands."""
    bench.say(f"the paths of {path_cost.PATH_CONFIG}'s tasks {', '.join(path_cost.PATH_TASKS)} under callgrind")
    try:
        paths = path_cost.path_instructions(root, path_cost.PATH_CALLS)
    except PcvccError as exc:
        bench.notes.append(f"the path evaluation was not counted: {exc}")
        return {}
    counts = [r["instructions"] for r in paths.values()]
    if all(counts):
        each = "; ".join(f"{path_cost.label(t, r)} {r['instructions']:.0f}" for t, r in paths.items())
        bench.notes.append(f"path evaluation (callgrind, per call): {each}: the longest costs "
                           f"{max(counts) / min(counts):.2f} times the shortest")
    return {path_cost.label(t, r): r["instructions"] for t, r in paths.items()}


def _closed_loops(bench: _Bench, qps: qp.QPSet, rows: list[Row], by_solver: dict[str, list[Row]]) -> None:
    """The task closed through each correct solver (--quick: the fastest only); its rows get the
    loop's tracking error."""
    best = fastest_qp(rows)
    loop_solvers = [name for name, rs in by_solver.items() if all(r.correct for r in rs)]
    if bench.options.quick and best is not None:
        loop_solvers = [name for name, rs in by_solver.items() if best in rs]
    for name in loop_solvers:
        bench.say(f"closed loop driven by {name} over {bench.states.n} periods")
        loop = tasks.qp_closed_loop(bench.states, qps, name)
        for r in by_solver[name]:
            r.track_err = loop.max_track_err
        if loop.wrong or loop.failed:
            bench.notes.append(f"closed loop with {name}: {loop.wrong} answers off the reference, {loop.failed} "
                               f"reported failures")
    if best is not None and best.track_err is None:
        bench.notes.append(f"{best.name} ({best.timed_by}) drove no closed loop")


def _pink_row(bench: _Bench, qps: qp.QPSet) -> Row:
    """pink's differential IK on the same states, open loop against its own QP, and closed loop."""
    reason = pink_ik.available()
    if reason is not None:
        return Row("pink (both arms)", "ik", "-", note=reason)
    states = bench.states
    bench.say(f"pink: {states.n} solves and a closed loop")
    pk = pink_ik.run_open_loop(states, qps.hi)
    loop_err = pink_ik.run_closed_loop(states, qps.hi)
    checked = int(np.count_nonzero(~pk.limit_active))
    wrong = int(np.count_nonzero(~(pk.errors[~pk.limit_active] <= qp.ANSWER_TOL)))
    s_pk = stats(pk.ns)
    if wrong:
        bench.notes.append(
            f"pink's answers are off the exact solution of its own QP by up to {np.nanmax(pk.errors):.1e} rad/s "
            f"({np.nanmax(pk.relative):.1e} relative), {wrong} of {checked} states past {qp.ANSWER_TOL:g}: daqp "
            f"regularises pink's nearly singular Hessian (J'J + {pink_ik.DAMPING:g} I); with eps_prox = 0 daqp "
            f"finds no solution at all")
    return Row("pink (both arms)", "ik", "Python clock", s_pk.median, s_pk.p99, s_pk.n, checked, wrong,
               float(np.nanmax(pk.errors)) if checked else None, float(loop_err.max()),
               f"{pink_ik.version()}; 12 joint rates, platform frozen (pink has no nonholonomic base), "
               f"position tasks for both hands to r_p(t + h), checked against pink's own QP in closed "
               f"form; model check {pink_ik.check_model(states):.1e} m")


def _task_rows(bench: _Bench, c_task: tasks.TaskRun, py_task: tasks.TaskRun) -> list[Row]:
    """The whole task by wall time: C harness, Python backend and (not --quick) the FMU."""
    rows = [Row(f"{TASK} 10 s, C harness", "task", "wall", c_task.wall_s * 1e9, track_err=c_task.max_track_err,
                n=1, note=c_task.note),
            Row(f"{TASK} 10 s, Python backend", "task", "wall", py_task.wall_s * 1e9,
                track_err=py_task.max_track_err, n=1, note=py_task.note)]
    if bench.options.quick:
        fmu = tasks.TaskRun("fmu", None, None, "not run with --quick")
    else:
        bench.say("whole task as an FMU")
        try:
            fmu = tasks.fmu_task(bench.states, bench.model)
        except PcvccError as exc:  # reported in the table: the rest of the bench still stands
            fmu = tasks.TaskRun("fmu", None, None, f"failed: {exc}")
    rows.append(Row(f"{TASK} 10 s, FMU", "task", "wall" if fmu.wall_s is not None else "-",
                    None if fmu.wall_s is None else fmu.wall_s * 1e9, track_err=fmu.max_track_err,
                    n=int(fmu.wall_s is not None), note=fmu.note))
    return rows


def _settings(bench: _Bench, qps: qp.QPSet, root: Path) -> dict:
    options, states = bench.options, bench.states
    return dict(quick=options.quick, task=TASK, states=states.n, rows=[int(states.rows[0]), int(states.rows[-1])],
                seed=options.seed, c_calls=options.c_calls, qp_c_calls=options.qp_c_calls,
                callgrind_calls=options.callgrind_calls, k_e=qps.k_e, kappa=qps.kappa_from,
                answer_tol=qp.ANSWER_TOL, solver_tol=qp_solvers.TOL, root=str(root),
                python_step_ops=states.setup.step.n_instructions())
