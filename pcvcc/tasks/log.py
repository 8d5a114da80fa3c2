"""A run's log: one row per control instant, named columns, written as CSV."""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from pcvcc.files import write_text


# The log schema: each field of a row, in order, with its size ("1", "nq" = 5 + 2m, "n" = 2 + 2m,
# "6") and what it holds. Written once: the column names (log_columns), the row itself (the
# generated <name>_log_row, which the C harness calls and log_row evaluates) and the C header's
# layout all come from it.
LOG_FIELDS: tuple[tuple[str, str, str], ...] = (
    ("t", "1", "time of the period [s]"),
    ("q", "nq", "the true configuration"),
    ("s", "6", "the DNN's s as the step got it"),
    ("omega", "n", "the step's command [rad/s]"),
    ("r", "6", "the true hands' points [m]"),
    ("r_p", "6", "the desired points [m]"),
    ("track_err", "1", "|r_p - r| of the true points [m]"),
    ("sl", "2", "the true left mount point's x, y [m]"),
    ("active", "n", "+1 / -1 on the upper / lower bound"),
    ("fault", "1", "the step's fault bits"),
)
# the row function's inputs: every field but the one it computes
LOG_INPUTS = tuple(name for name, _, _ in LOG_FIELDS if name != "track_err")


def _sizes(m: int) -> dict[str, int]:
    return {"1": 1, "2": 2, "6": 6, "nq": 5 + 2 * m, "n": 2 + 2 * m}


def log_columns(m: int) -> list[str]:
    """Column names, 1-based indices in the FMI structured style."""
    q = ["x_sp", "y_sp", "mu", "phi_l", "phi_r"] + [f"theta_l[{i + 1}]" for i in range(m)] + \
        [f"theta_r[{i + 1}]" for i in range(m)]
    out = []
    for name, size, _ in LOG_FIELDS:
        k = _sizes(m)[size]
        if name == "q":
            out += q
        elif name == "sl":
            out += ["x_sl", "y_sl"]
        else:
            out += [name] if size == "1" else [f"{name}[{i + 1}]" for i in range(k)]
    return out


def log_function(m: int) -> ca.Function:
    """The row as a Function of LOG_INPUTS (s_l's x and y as `sl`): the generated row writer."""
    sizes = _sizes(m)
    sym = {name: ca.SX.sym(name, sizes[size]) for name, size, _ in LOG_FIELDS if name != "track_err"}
    parts = [sym[name] if name != "track_err" else ca.norm_2(sym["r_p"] - sym["r"]) for name, _, _ in LOG_FIELDS]
    return ca.Function("log_row", [sym[n] for n in LOG_INPUTS], [ca.vertcat(*parts)], list(LOG_INPUTS), ["row"])


_ROW: dict[int, ca.Function] = {}


def log_row(t: float, q: np.ndarray, s: np.ndarray, omega: np.ndarray, r: np.ndarray, r_p: np.ndarray,
            s_l: np.ndarray, active: np.ndarray, fault: float) -> np.ndarray:
    """One row in log_columns order, by the generated row's Function (so C and Python rows agree to
    the bit, the tracking error |r_p - r| included) [m]."""
    m = (np.size(q) - 5) // 2
    if m not in _ROW:
        _ROW[m] = log_function(m)
    return np.asarray(_ROW[m](t, q, s, omega, r, r_p, np.asarray(s_l)[:2], active, fault)).ravel()


@dataclass
class RunLog:
    """Row k holds the state at t_k = k h, the measurement, r_p(t_k), the omega computed there
    (applied over [t_k, t_k + h]; the last row's omega is computed but not applied) and the
    step's fault code (FAULT_* bits of pcvcc.controller.faults; 0 when healthy)."""

    m: int
    data: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def columns(self) -> list[str]:
        return log_columns(self.m)

    def col(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def block(self, name: str) -> np.ndarray:
        """All columns `name[i]` as a (rows, k) array."""
        idx = [i for i, c in enumerate(self.columns) if c.startswith(name + "[")]
        return self.data[:, idx]

    def write_csv(self, path: Path) -> None:
        """Write atomically: a reader never sees half a log."""
        text = io.StringIO()
        text.write(",".join(self.columns) + "\n")
        np.savetxt(text, self.data, delimiter=",", fmt="%.17g")
        write_text(path, text.getvalue())

    @classmethod
    def read_csv(cls, path: Path, m: int) -> "RunLog":
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        return cls(m=m, data=data)
