"""Whole closed-loop tasks, timed, and the closed loops run by the alternatives.

Whole tasks (the 10 s ok-straight at the config's rate), each by the product's own backend:
the C harness built by the bench (pcvcc.backends.c.run_c on the bench's generated and build
folders: the same build as the timed step, full log written), the Python backend (run_python,
the run the bench states come from) and the FMU (pcvcc.backends.fmu.run_fmu; the export is not
timed, the run is).

Closed loops of an alternative: from the first bench state, over the states' time span, the
alternative's omega held over each period by the Python plant, the tracking error |r_p - r|
measured as the task logs it. A QP solver drives the loop with its solution of Eq. 12 (rhs
r_p' + k_e (r_p - r)); its answer is checked against the reference at every period there too.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from pcvcc.backends.c import run_c
from pcvcc.backends.fmu import prepare_fmu, run_fmu
from pcvcc.bench.c_step import BenchModel
from pcvcc.bench.qp import ANSWER_TOL, QPSet, qp_at, qp_terms, solve_reference
from pcvcc.bench.qp_solvers import make_solver
from pcvcc.bench.states import BenchStates
from pcvcc.errors import PcvccError
from pcvcc.tasks.log import RunLog
from pcvcc.tasks.plant import Plant


@dataclass(frozen=True)
class TaskRun:
    """One whole task on one backend.

    Attributes:
        backend: "c", "python", "fmu".
        wall_s: wall time of the run [s] (None: not run).
        max_track_err: largest |r_p - r| over the task [m].
        note: how it was run, or why not.
        step_ns: the harness's own per-call statistics of the step [ns], where it has them.
    """

    backend: str
    wall_s: float | None
    max_track_err: float | None
    note: str
    step_ns: dict | None = None
    log: RunLog | None = None


def c_harness_task(states: BenchStates, model: BenchModel) -> TaskRun:
    """The whole task in the C harness, as `pcvcc run --backend c` runs it (every row through the pipe)."""
    t0 = time.perf_counter()
    log = run_c(states.setup, built=model.build)  # generated and built by c_step.prepare: not timed
    wall = time.perf_counter() - t0
    return TaskRun("c", wall, float(log.col("track_err").max()),
                   f"run_c ({model.build.harness.name}): {log.data.shape[0]} periods, every row read from the pipe",
                   step_ns=log.meta["c_timing"].get("step_ns"), log=log)


def python_task(states: BenchStates) -> TaskRun:
    """The Python backend's whole run: the one the states were taken from."""
    log = states.log
    return TaskRun("python", states.python_wall_s, float(log.col("track_err").max()),
                   f"run_python: {log.data.shape[0]} periods (CasADi step from Python, Python plant)", log=log)


def fmu_task(states: BenchStates, model: BenchModel) -> TaskRun:
    """The FMU co-simulation: exported from the bench's generated folder (not timed), then run."""
    config = states.setup.config
    where = dict(generated_root=model.generated_root, fmu_path=model.build_root / "fmu" / f"{config.name}.fmu")
    fmu = prepare_fmu(states.setup, **where)
    t0 = time.perf_counter()
    log = run_fmu(states.setup, fmu)
    wall = time.perf_counter() - t0
    return TaskRun("fmu", wall, float(log.col("track_err").max()),
                   f"run_fmu: {log.data.shape[0]} communication points (fmpy FMU2Slave, Python plant)", log=log)


@dataclass(frozen=True)
class ClosedLoop:
    """An alternative driving the robot over the states' time span.

    Attributes:
        track_err: |r_p - r| per period [m].
        wrong: periods where the solver's answer was off the reference by more than ANSWER_TOL.
        failed: periods where the solver reported failure.
    """

    track_err: np.ndarray
    wrong: int = 0
    failed: int = 0

    @property
    def max_track_err(self) -> float:
        return float(self.track_err.max())


def qp_closed_loop(states: BenchStates, qps: QPSet, solver_name: str | None) -> ClosedLoop:
    """Eq. 12 solved every period by `solver_name` (None: the reference) drives the plant."""
    setup = states.setup
    terms = qp_terms(setup.config, setup.h)
    plant = Plant(setup.config)
    solver = make_solver(solver_name, qps) if solver_name is not None else None
    q = states.q[0].copy()
    err = np.zeros(states.n)
    wrong = failed = 0
    for i in range(states.n):
        t = states.t[0] + i * states.h
        r_p, dr_p = (np.asarray(v).ravel() for v in setup.path(t)[:2])
        err[i] = np.linalg.norm(r_p - plant.measure(q))
        if i + 1 == states.n:
            break
        K, v, c = qp_at(terms, t, q, r_p, dr_p, setup.params, qps.k_e, qps.kappa_from != "zero")
        ref, _ = solve_reference(K, v, c, qps.lo, qps.hi)
        if solver is None:
            x = ref
        else:
            one = QPSet(K=K[None], K_sparsity=qps.K_sparsity, v=v[None], c=c[None], lo=qps.lo, hi=qps.hi,
                        k_e=qps.k_e, kappa_from=qps.kappa_from)
            x, ok, _ = solver.solve(*solver.data(one)[0])
            failed += not ok
            wrong += ref is None or not np.abs(x - ref).max() <= ANSWER_TOL
        if x is None or not np.all(np.isfinite(x)):
            raise PcvccError(f"no QP answer to drive the loop at t = {t:g} s")
        q = plant.advance(q, x, states.h)
    return ClosedLoop(track_err=err, wrong=wrong, failed=failed)
