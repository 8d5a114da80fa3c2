"""Eq. 12 at each state, and its reference solution.

The QP the PCVCC step stands in for, in the sign convention of the step (docs/theory.md, "The law
at a fixed rate": "the paper's QP writes +kappa' omega ... which would push the other way"):

    minimise    1/2 w'w - kappa'w        (14 variables: 2 wheel rates, 2 x 6 joint rates)
    subject to  K(q) w = v               (6 equalities: both end-effector velocities)
                omega_min <= w <= omega_max   (14 bounds)

with kappa = alpha (I - K^+ K) L the criterion's null-space term (Eq. 21) at that state, and
v = r_p' + k_e (r_p - r): Eq. 12's r_p' plus a proportional correction of the position error, so
that the QP's answer can also drive the closed loop (k_e = 0 is Eq. 12 as printed).

The reference is exact and needs no optional solver: a semismooth Newton iteration on the
6-dimensional dual (`solve_reference`), accepted only when the KKT conditions hold to `KKT_TOL`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.bench.states import BenchStates
from pcvcc.controller import criterion, linalg
from pcvcc.controller.params import ParamLayout
from pcvcc.tasks.robots import robot_for

KKT_TOL = 1e-9       # reference acceptance: residuals and multiplier signs, scaled to the data
ANSWER_TOL = 1e-6    # a solver's answer is wrong when max |w - w_ref| exceeds this [rad/s]
DEFAULT_K_E = 500.0  # [1/s] proportional correction of the position error in v


@dataclass(frozen=True)
class QPSet:
    """Eq. 12 at N states.

    Attributes:
        K: constraint matrices (N x 6 x n) [m/rad].
        K_sparsity: K's structural sparsity (the same at every state; zero blocks of K are
            structural zeros that a sparse solver may exploit).
        v: equality right-hand sides (N x 6) [m/s].
        c: linear cost terms, -kappa (N x n) [rad/s].
        lo: lower bounds (n) [rad/s].
        hi: upper bounds (n) [rad/s].
        k_e: the position-error gain in v [1/s].
        kappa_from: "criterion (Eq. 21)" or "zero".
    """

    K: np.ndarray
    K_sparsity: ca.Sparsity
    v: np.ndarray
    c: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    k_e: float
    kappa_from: str

    @property
    def n_states(self) -> int:
        return self.K.shape[0]

    @property
    def n(self) -> int:
        return self.K.shape[2]

    def K_nonzeros(self, i: int) -> np.ndarray:
        """K at state i as its structural nonzeros, column-major (CSC order, as CasADi and osqp)."""
        return self.K[i].ravel(order="F")[_csc_index(self.K_sparsity)]


def _csc_index(sp: ca.Sparsity) -> np.ndarray:
    """Flat column-major indices of sp's nonzeros."""
    row = np.asarray(sp.row())
    col = np.repeat(np.arange(sp.size2()), np.diff(np.asarray(sp.colind())))
    return col * sp.size1() + row


def qp_terms(config, h: float) -> ca.Function:
    """Function (t, q, p) -> (K, kappa, r) of the step's model and criterion at period h."""
    model = robot_for(config)
    layout = ParamLayout.for_arms(config.m)
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", model.nq)
    p = ca.SX.sym("p", layout.size)
    P = layout.unpack(p)
    r, K, s_l, C2 = model.kinematics(q)
    I = criterion.criterion_vector(t, q, s_l, P, model.m, h)
    L = criterion.least_squares_L(C2, P["b"], I)
    kappa = criterion.kappa(K, linalg.ldl(linalg.gram(K)), L, P["alpha"])  # Eq. 21, as the step has it
    return ca.Function("bench_qp_terms", [t, q, p], [K, kappa, r], ["t", "q", "p"], ["K", "kappa", "r"])


def qp_at(terms: ca.Function, t: float, q: np.ndarray, r_p: np.ndarray, dr_p: np.ndarray,
          params: np.ndarray, k_e: float, with_kappa: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(K, v, c) of Eq. 12 at one state (for closed loops); r comes from the model."""
    K, kappa, r = terms(t, q, params)
    K = np.asarray(K)
    c = -np.asarray(kappa).ravel() if with_kappa else np.zeros(K.shape[1])
    return K, dr_p + k_e * (r_p - np.asarray(r).ravel()), c


def build_qp_set(states: BenchStates, *, k_e: float = DEFAULT_K_E, with_kappa: bool = True) -> QPSet:
    """Eq. 12 at every state of `states`."""
    setup = states.setup
    config = setup.config
    terms = qp_terms(config, setup.h)
    n_states = states.n
    K, kappa, r = terms.map(n_states)(states.t[None, :], states.q.T, setup.params)
    n = robot_for(config).n_omega
    K = np.asarray(K).reshape(6, n, n_states, order="F").transpose(2, 0, 1)  # horzcat of N blocks
    layout = ParamLayout.for_arms(config.m)
    lo = setup.params[layout.field("omega_min").offset:][:n].copy()
    hi = setup.params[layout.field("omega_max").offset:][:n].copy()
    c = -np.asarray(kappa).T if with_kappa else np.zeros((n_states, n))
    v = states.dr_p + k_e * (states.r_p - np.asarray(r).T)
    return QPSet(K=np.ascontiguousarray(K), K_sparsity=terms.sparsity_out(0), v=v, c=np.ascontiguousarray(c), lo=lo, hi=hi,
                 k_e=k_e, kappa_from="criterion (Eq. 21)" if with_kappa else "zero")


@dataclass(frozen=True)
class Reference:
    """The reference solutions.

    Attributes:
        x: solutions (N x n) [rad/s]; NaN rows where none was certified.
        certified: whether each state's KKT conditions were verified.
        n_active: bounds active at the solution, per state.
    """

    x: np.ndarray
    certified: np.ndarray
    n_active: np.ndarray


def solve_reference(K: np.ndarray, v: np.ndarray, c: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                    *, max_iter: int = 100) -> tuple[np.ndarray | None, int]:
    """The exact solution of min 1/2 w'w + c'w s.t. K w = v, lo <= w <= hi, or None.

    Through the dual, which has only the 6 equality multipliers y: the Lagrangian's minimiser over
    the box is w(y) = clip(K'y - c, lo, hi), and the dual function is concave and piecewise
    quadratic with gradient v - K w(y). A semismooth Newton iteration with backtracking on it
    (Jacobian K_F K_F' over the unclipped variables F) stops when K w(y) = v holds to KKT_TOL:
    then w(y) minimises the Lagrangian over the box and is feasible, which is the whole of the
    KKT conditions (complementarity holds by the clip), so w(y) is the unique optimum.

    Returns:
        (w, number of bounds active at w), or (None, -1) if it did not converge (infeasible QP).
    """
    m = K.shape[0]
    scale = 1.0 + max(np.abs(v).max(), np.abs(c).max(), np.abs(K).max())
    tol = KKT_TOL * scale

    def clipped(y):
        u = K.T @ y - c
        return u, np.clip(u, lo, hi)

    def slope(y, d):                  # derivative of the dual along d: decreasing (concave dual)
        return d @ (v - K @ clipped(y)[1])

    y = np.linalg.lstsq(K @ K.T, v + K @ c, rcond=None)[0]   # the answer when no bound is active
    for _ in range(max_iter):
        u, w = clipped(y)
        res = v - K @ w
        if np.abs(res).max() <= tol:
            return w, int(np.count_nonzero((u <= lo) | (u >= hi)))
        free = (u > lo) & (u < hi)
        KF = K[:, free]
        d = np.linalg.solve(KF @ KF.T + 1e-14 * scale * np.eye(m), res)
        # exact line search: the dual along d is concave and piecewise quadratic, so bisect its
        # slope for the maximiser in (0, t_hi], extending t_hi while the slope stays positive
        t_lo, t_hi = 0.0, 1.0
        while slope(y + t_hi * d, d) > 0 and t_hi < 1e6:
            t_lo, t_hi = t_hi, 2.0 * t_hi
        if slope(y + t_hi * d, d) <= 0:
            for _ in range(60):
                mid = 0.5 * (t_lo + t_hi)
                if slope(y + mid * d, d) > 0:
                    t_lo = mid
                else:
                    t_hi = mid
        y = y + t_hi * d
    return None, -1


def reference(qps: QPSet) -> Reference:
    """Reference solutions at every state."""
    x = np.full((qps.n_states, qps.n), np.nan)
    ok = np.zeros(qps.n_states, dtype=bool)
    n_active = np.full(qps.n_states, -1)
    for i in range(qps.n_states):
        w, k = solve_reference(qps.K[i], qps.v[i], qps.c[i], qps.lo, qps.hi)
        if w is not None:
            x[i], ok[i], n_active[i] = w, True, k
    return Reference(x=x, certified=ok, n_active=n_active)


def answer_errors(x: np.ndarray, ref: Reference) -> np.ndarray:
    """max |x - x_ref| per state [rad/s]; NaN where there is no reference or no answer."""
    err = np.abs(np.asarray(x, dtype=float) - ref.x).max(axis=1)
    err[~ref.certified] = np.nan
    return err
