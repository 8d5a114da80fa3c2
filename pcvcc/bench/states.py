"""The benchmark's states: consecutive control instants of the ok-straight closed loop.

Every alternative is timed and checked on the same states, taken in time order (warm starts see
what a controller sees: the previous period's problem). They come from one Python-backend run
of the task (`run_python`), whose wall time is also a whole-task measurement. A full bench uses
every instant of the task; a quick one a seeded window of consecutive instants.

The step's inputs at each state are the run's: t, q, s, r_p, dr_p, ddr_p, p from the log and the
path (the ideal plant: the measurement is the true q), the sensor's sequence counter seq = k + 1
(a fresh measurement every period, as run_python feeds it), age -1 (the configured delay),
hold = 1, and the step's memory mem,
which the log does not keep: it is replayed by running the step over the rows in order, each
row's mem_next the next row's mem. The step's omega there must then be the logged one, which is
checked.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from pcvcc.backends.python import run_python
from pcvcc.backends.setup import TaskSetup, setup_task
from pcvcc.config.schema import Config
from pcvcc.errors import PcvccError
from pcvcc.tasks.log import RunLog

TASK = "ok-straight"


@dataclass(frozen=True)
class BenchStates:
    """N consecutive control instants and the step inputs there.

    Attributes:
        setup: the resolved task (its step, path and parameters).
        log: the whole task's Python-backend log the states are taken from.
        python_wall_s: that run's wall time [s].
        rows: the log rows the states are (consecutive indices).
        t: time of each state (N) [s].
        q: configuration (N x nq).
        s: the step's auxiliary state (N x 6).
        r: measured end-effector points (N x 6) [m].
        r_p: desired end-effector points (N x 6) [m].
        dr_p: their rates (N x 6) [m/s].
        omega: the step's output there, from the log (N x n_omega) [rad/s].
        extra: the step's other inputs by name (seq, mon: N x size).
    """

    setup: TaskSetup
    log: RunLog
    python_wall_s: float
    rows: np.ndarray
    t: np.ndarray
    q: np.ndarray
    s: np.ndarray
    r: np.ndarray
    r_p: np.ndarray
    dr_p: np.ndarray
    omega: np.ndarray
    extra: dict

    @property
    def n(self) -> int:
        return len(self.t)

    def every(self, k: int) -> BenchStates:
        """Every k-th of these states, from the first."""
        keep = np.arange(0, self.n, k)
        return replace(self, rows=self.rows[keep], t=self.t[keep], q=self.q[keep], s=self.s[keep], r=self.r[keep],
                       r_p=self.r_p[keep], dr_p=self.dr_p[keep], omega=self.omega[keep],
                       extra={name: v[keep] for name, v in self.extra.items()})

    @property
    def h(self) -> float:
        """Control period [s]."""
        return self.setup.h

    def inputs(self) -> list[np.ndarray]:
        """The step's inputs in input-index order, each N x size."""
        by_name = dict(t=self.t[:, None], q=self.q, s=self.s, r_p=self.r_p, dr_p=self.dr_p,
                       p=np.broadcast_to(self.setup.params, (self.n, len(self.setup.params))), **self.extra)
        return _in_order(self.setup.step, by_name)

    def step_records(self) -> np.ndarray:
        """One row per state: the step's inputs concatenated in input-index order (N x sum of sizes)."""
        step = self.setup.step
        blocks = self.inputs()
        for i, block in enumerate(blocks):
            if block.shape[1] != step.nnz_in(i):
                raise PcvccError(f"step input {step.name_in(i)!r} has {step.nnz_in(i)} entries, "
                                 f"the states {block.shape[1]}")
        return np.ascontiguousarray(np.hstack(blocks), dtype="<f8")

    def step_outputs(self) -> dict[str, np.ndarray]:
        """The CasADi step's outputs at every state, by name (each N x size)."""
        return _evaluate(self.setup.step, self.inputs())

    def write_step_records(self, path: Path) -> Path:
        """Write step_records() as raw little-endian float64, the C timing program's input."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.step_records().tofile(path)
        return path


def _in_order(step, by_name: dict) -> list[np.ndarray]:
    unknown = [name for name in step.name_in() if name not in by_name]
    if unknown:
        raise PcvccError(f"the bench does not know what to feed the step's inputs {unknown}: "
                         f"pcvcc/bench/states.py needs them", value=unknown, allowed=sorted(by_name))
    return [np.asarray(by_name[name], dtype=float).reshape(len(by_name["t"]), -1) for name in step.name_in()]


def _evaluate(step, inputs: list[np.ndarray]) -> dict[str, np.ndarray]:
    n = inputs[0].shape[0]
    out = step.map(n)(*[block.T for block in inputs])
    return {step.name_out(i): np.asarray(out[i]).reshape(-1, n).T for i in range(step.n_out())}


def _replayed_inputs(step, core: dict, n_rows: int, initial_memory) -> dict:
    """seq, hold and mem along the whole run (see the module docstring)."""
    extra = dict(seq=np.arange(1, n_rows + 1, dtype=float)[:, None], hold=np.ones((n_rows, 1)),
                 age=-np.ones((n_rows, 1)), ddr_p=core["ddr_p"])
    mem = np.empty((n_rows, initial_memory.size))
    mem[0] = initial_memory
    rows = _in_order(step, dict(core, mem=mem, **extra))
    i_mem, i_next = step.index_in("mem"), step.index_out("mem_next")
    for k in range(n_rows - 1):
        args = [block[k] for block in rows]
        args[i_mem] = mem[k]
        mem[k + 1] = np.asarray(step(*args)[i_next]).ravel()
    return dict(extra, mem=mem)


def sample_states(config: Config, *, window: int | None = None, seed: int = 6) -> BenchStates:
    """Run ok-straight with the Python backend and take its states.

    Args:
        config: the robot config.
        window: number of consecutive states, at a seeded random start (default: all of them).
        seed: the window's seed.
    """
    setup = setup_task(config, TASK)
    t0 = time.perf_counter()
    log = run_python(setup)
    wall = time.perf_counter() - t0
    n_rows = log.data.shape[0]
    if window is None or window >= n_rows:
        rows = np.arange(n_rows)
    else:
        start = int(np.random.default_rng(seed).integers(0, n_rows - window + 1))
        rows = np.arange(start, start + window)
    t_all = log.col("t")
    r_p_all, dr_p_all, ddr_p_all = (np.asarray(v).T for v in setup.path.map(n_rows)(t_all[None, :]))
    q_cols = [log.columns.index(c) for c in log.columns[1:6 + 2 * config.m]]
    q_all = log.data[:, q_cols]
    core = dict(t=t_all[:, None], q=q_all, s=log.block("s"), r_p=r_p_all, dr_p=dr_p_all, ddr_p=ddr_p_all,
                p=np.broadcast_to(setup.params, (n_rows, len(setup.params))))
    extra = _replayed_inputs(setup.step, core, n_rows, setup.initial_memory())
    states = BenchStates(setup=setup, log=log, python_wall_s=wall, rows=rows, t=t_all[rows], q=q_all[rows],
                         s=log.block("s")[rows], r=log.block("r")[rows], r_p=r_p_all[rows], dr_p=dr_p_all[rows],
                         omega=log.block("omega")[rows], extra={k: v[rows] for k, v in extra.items()})
    replayed = states.step_outputs()["omega"]
    if not np.array_equal(replayed, states.omega):
        raise PcvccError(f"the step's omega on the bench states differs from the run's by "
                         f"{np.abs(replayed - states.omega).max():.3g} rad/s: the states are not the run's")
    return states
