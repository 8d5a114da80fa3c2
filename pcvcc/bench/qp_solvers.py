"""The established QP solvers on Eq. 12, state after state, each an optional dependency.

Every solver is called from Python on the same `QPSet`, in time order, and timed per call with
perf_counter_ns around what a controller would do per period once its data is in the solver's
format (update the solver's data, solve, read x); the data is laid out before the clock starts. Where the solver reports its own time (proxsuite, daqp, osqp measure inside their C or
C++ code), that is kept too, as the solver's cost without Python. Tolerances are set tight
enough that a converged answer is within `qp.ANSWER_TOL` of the reference; the answer is
checked on every state by the caller, whatever status the solver reports.

A solver whose package is missing is reported as not installed (`pip install .[bench]`).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import time
from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np
import scipy.sparse as sps

from pcvcc.bench.qp import QPSet

TOL = 1e-9  # absolute tolerance asked of iterative solvers


@dataclass
class SolverRun:
    """One solver over all states.

    Attributes:
        name: the row's name in the table.
        package: the Python package (distribution) and its version.
        how: settings and warm start, in words.
        x: answers (N x n), NaN where the solver gave none.
        ns: per-call time seen from Python [ns].
        internal_ns: per-call time the solver measured itself [ns], or None.
        reported_ok: whether the solver reported success, per state.
    """

    name: str
    package: str
    how: str
    x: np.ndarray
    ns: np.ndarray
    internal_ns: np.ndarray | None = None
    reported_ok: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))


@dataclass(frozen=True)
class Missing:
    """A solver that could not run: its package is not installed, or it failed to set up."""

    name: str
    package: str
    reason: str


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def _have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def _rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per state, a then b (either may be one row for all states), as a C-contiguous N x k array."""
    n_states = max(np.atleast_2d(a).shape[0], np.atleast_2d(b).shape[0])
    a2 = np.broadcast_to(np.atleast_2d(a), (n_states, np.shape(a)[-1]))
    b2 = np.broadcast_to(np.atleast_2d(b), (n_states, np.shape(b)[-1]))
    return np.ascontiguousarray(np.hstack([a2, b2]), dtype=float)


class Solver:
    """One QP solver set up for Eq. 12's shape (from a QPSet's first state).

    `data(qps)` lays every state's QP out in the solver's own format (not timed); `solve(*d)`
    solves one and returns (x, reported success, the solver's own time [ns] or None).
    """

    name = ""
    dist = ""
    how = ""

    def data(self, qps: QPSet) -> list[tuple]:
        raise NotImplementedError

    def solve(self, *args) -> tuple[np.ndarray, bool, int | None]:
        raise NotImplementedError

    @property
    def package(self) -> str:
        return f"{self.dist} {_version(self.dist)}"


class Proxsuite(Solver):
    """proxsuite's dense ProxQP with box constraints; warm: from the previous state's solution."""

    dist = "proxsuite"

    def __init__(self, qps: QPSet, warm: bool):
        import proxsuite

        pq = proxsuite.proxqp
        self.name = "proxsuite" + (" warm" if warm else " cold")
        self.how = (f"dense, box constraints, eps_abs {TOL:g}, "
                    + ("warm start from the previous state's result" if warm else "no initial guess (cold)"))
        qp = pq.dense.QP(qps.n, qps.K.shape[1], 0, True)
        qp.settings.eps_abs = TOL
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        qp.settings.compute_timings = True
        qp.settings.initial_guess = (pq.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT if warm
                                     else pq.InitialGuess.NO_INITIAL_GUESS)
        qp.init(np.eye(qps.n), qps.c[0], qps.K[0], qps.v[0], None, None, None, qps.lo, qps.hi)
        self.qp = qp
        self.solved = pq.QPSolverOutput.PROXQP_SOLVED

    def data(self, qps):
        return [(qps.c[i], qps.K[i], qps.v[i]) for i in range(qps.n_states)]

    def solve(self, g, A, b):
        self.qp.update(g=g, A=A, b=b)
        self.qp.solve()
        info = self.qp.results.info
        return self.qp.results.x.copy(), info.status == self.solved, round(1e3 * info.run_time)  # [us]


class Daqp(Solver):
    """daqp, a dual active-set solver: bounds as simple bounds, K w = v as equalities (sense 5)."""

    name = dist = "daqp"
    how = "cold (no warm start), default tolerances"

    def __init__(self, qps: QPSet):
        import daqp

        self._solve = daqp.solve
        self.H = np.eye(qps.n)
        self.sense = np.r_[np.zeros(qps.n), np.full(qps.K.shape[1], 5)].astype(np.intc)

    def data(self, qps):
        # C-contiguous rows: daqp's wrapper reads a strided view as if it were contiguous (seen with
        # daqp 0.11: exit flag -1 and a wrong x, no error)
        bu, bl = _rows(qps.hi, qps.v), _rows(qps.lo, qps.v)
        return [(qps.c[i], qps.K[i], bu[i], bl[i]) for i in range(qps.n_states)]

    def solve(self, f, A, bu, bl):
        x, _, flag, info = self._solve(self.H, f, A, bu, bl, self.sense)
        return x, flag == 1, round(1e9 * (info["setup_time"] + info["solve_time"]))


def _osqp_matrix(qps: QPSet) -> tuple[sps.csc_matrix, np.ndarray, np.ndarray]:
    """A = [K; I] in CSC with K's structural pattern; also where K's nonzeros go in A.data, and A.data."""
    sp = qps.K_sparsity
    colind, row = np.asarray(sp.colind()), np.asarray(sp.row())
    me, n = qps.K.shape[1], qps.n
    indices, where_k, where_i, indptr = [], [], [], [0]
    pos = 0
    for j in range(n):
        rows = row[colind[j]:colind[j + 1]]
        indices.extend(rows)
        where_k.extend(range(pos, pos + len(rows)))
        pos += len(rows)
        indices.append(me + j)
        where_i.append(pos)
        pos += 1
        indptr.append(pos)
    data = np.zeros(pos)
    data[where_i] = 1.0
    data[where_k] = qps.K_nonzeros(0)
    A = sps.csc_matrix((data, np.asarray(indices), np.asarray(indptr)), shape=(me + n, n))
    return A, np.asarray(where_k), data


class Osqp(Solver):
    """osqp (ADMM), sparse [K; I], warm-started from the previous solution, with polishing."""

    name = dist = "osqp"
    how = f"sparse [K; I], eps_abs {TOL:g}, polishing, warm start from the previous solution"

    def __init__(self, qps: QPSet):
        import osqp

        A, self.where_k, self.template = _osqp_matrix(qps)
        self.solver = osqp.OSQP()
        self.solver.setup(sps.eye(qps.n, format="csc"), qps.c[0], A, np.r_[qps.v[0], qps.lo],
                          np.r_[qps.v[0], qps.hi], verbose=False, eps_abs=TOL, eps_rel=0.0, polishing=True,
                          warm_starting=True, max_iter=20000)
        self.solved = osqp.SolverStatus.OSQP_SOLVED

    def data(self, qps):
        Ax = np.tile(self.template, (qps.n_states, 1))
        for i in range(qps.n_states):
            Ax[i, self.where_k] = qps.K_nonzeros(i)
        lower, upper = _rows(qps.v, qps.lo), _rows(qps.v, qps.hi)
        return [(qps.c[i], Ax[i], lower[i], upper[i]) for i in range(qps.n_states)]

    def solve(self, q, Ax, l, u):
        self.solver.update(q=q, Ax=Ax, l=l, u=u)
        res = self.solver.solve(raise_error=False)  # the status is read below, as for the others
        info = res.info
        return (np.array(res.x), info.status_val == self.solved,
                round(1e9 * (info.update_time + info.solve_time + info.polish_time)))


QRQP_OPTIONS = dict(print_iter=False, print_header=False, print_info=False, error_on_fail=False)


def qrqp_solver(qps: QPSet, name: str = "bench_qrqp") -> ca.Function:
    """CasADi's qrqp (active set, sparse QR) for Eq. 12's sparsity: H = I, A = K's pattern."""
    return ca.conic(name, "qrqp", {"h": ca.Sparsity.diag(qps.n), "a": qps.K_sparsity}, QRQP_OPTIONS)


class QrqpPython(Solver):
    """qrqp called through casadi from Python, cold (x0 = 0) at every state."""

    name = "qrqp (Python)"
    dist = "casadi"
    how = "casadi.conic('qrqp'), cold, default tolerances"

    def __init__(self, qps: QPSet):
        self.solver = qrqp_solver(qps)
        self.H = ca.DM.eye(qps.n)
        self.lo, self.hi = ca.DM(qps.lo), ca.DM(qps.hi)

    def data(self, qps):
        return [(ca.DM(qps.c[i]), ca.DM(qps.K_sparsity, qps.K_nonzeros(i)), ca.DM(qps.v[i]))
                for i in range(qps.n_states)]

    def solve(self, g, a, v):
        out = self.solver(h=self.H, g=g, a=a, lba=v, uba=v, lbx=self.lo, ubx=self.hi)
        return np.asarray(out["x"]).ravel(), bool(self.solver.stats()["success"]), None


def run_solver(solver: Solver, qps: QPSet) -> SolverRun:
    """`solver` on every state of `qps` in order, each call timed."""
    data = solver.data(qps)
    n_states = qps.n_states
    x = np.full((n_states, qps.n), np.nan)
    ns = np.zeros(n_states, dtype=np.int64)
    internal = np.zeros(n_states, dtype=np.int64)
    ok = np.zeros(n_states, dtype=bool)
    has_internal = True
    clock = time.perf_counter_ns
    for i in range(n_states):
        t0 = clock()
        xi, oki, own = solver.solve(*data[i])
        t1 = clock()
        x[i], ns[i], ok[i] = xi, t1 - t0, oki
        if own is None:
            has_internal = False
        else:
            internal[i] = own
    return SolverRun(solver.name, solver.package, solver.how, x, ns, internal if has_internal else None, ok)


@dataclass(frozen=True)
class SolverSpec:
    name: str
    dist: str       # the distribution that provides it
    module: str     # the module that must import
    make: Callable[[QPSet], Solver]


SOLVERS: tuple[SolverSpec, ...] = (
    SolverSpec("proxsuite warm", "proxsuite", "proxsuite", lambda q: Proxsuite(q, warm=True)),
    SolverSpec("proxsuite cold", "proxsuite", "proxsuite", lambda q: Proxsuite(q, warm=False)),
    SolverSpec("daqp", "daqp", "daqp", Daqp),
    SolverSpec("osqp", "osqp", "osqp", Osqp),
    SolverSpec("qrqp (Python)", "casadi", "casadi", QrqpPython),
)


def make_solver(name: str, qps: QPSet) -> Solver:
    """A fresh solver of SOLVERS by name, set up on qps's first state."""
    return next(spec for spec in SOLVERS if spec.name == name).make(qps)


def run_solvers(qps: QPSet, log: Callable[[str], None] = lambda s: None) -> list[SolverRun | Missing]:
    """Every solver of SOLVERS on every state; missing or failing ones come back as Missing."""
    out: list[SolverRun | Missing] = []
    for spec in SOLVERS:
        if not _have(spec.module):
            out.append(Missing(spec.name, spec.dist, "not installed (pip install .[bench])"))
            log(f"{spec.name}: not installed")
            continue
        log(f"{spec.name}: {qps.n_states} solves")
        try:
            out.append(run_solver(spec.make(qps), qps))
        except Exception as exc:  # a broken optional solver is a finding, not a crash
            out.append(Missing(spec.name, f"{spec.dist} {_version(spec.dist)}", f"failed: {type(exc).__name__}: {exc}"))
    return out


_DAQP_SCRIPT = """\
import sys
import numpy as np
import daqp
d = np.load(sys.argv[1])
n = int(sys.argv[2])
H, sense = d["H"], d["sense"]
K, c, bu, bl = (np.ascontiguousarray(d[k]) for k in ("K", "c", "bu", "bl"))
for i in range(n):
    j = i % len(c)
    daqp.solve(H, c[j], K[j], bu[j], bl[j], sense)
"""


def daqp_callgrind(qps: QPSet, work, calls: int, count: Callable) -> float | None:
    """Instructions per solve inside daqp's C entry point (daqp_quadprog: setup, solve, free),
    by running the same solves from a Python subprocess under callgrind; None without valgrind.

    Args:
        count: c_step.callgrind_per_call (passed in to keep this module free of the C side).
    """
    import sys
    from pathlib import Path

    work = Path(work)
    solver = Daqp(qps)
    bu, bl = _rows(qps.hi, qps.v), _rows(qps.lo, qps.v)
    data = work / "daqp_qps.npz"
    np.savez(data, H=solver.H, sense=solver.sense, K=qps.K, c=qps.c, bu=bu, bl=bl)
    script = work / "daqp_solves.py"
    script.write_text(_DAQP_SCRIPT)
    return count([sys.executable, str(script), str(data), str(calls)], "daqp_quadprog", calls)
