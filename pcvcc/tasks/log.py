"""A run's log: one row per control instant, named columns, written as CSV."""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pcvcc.files import write_text


def log_columns(m: int) -> list[str]:
    """Column names, 1-based indices in the FMI structured style. The C harness writes the same
    row (firmware_sim/harness.c, log_row; its header comes from the generated config header)."""
    n = 2 + 2 * m
    vec = lambda name, k: [f"{name}[{i + 1}]" for i in range(k)]  # noqa: E731
    return (["t", "x_sp", "y_sp", "mu", "phi_l", "phi_r"] + vec("theta_l", m) + vec("theta_r", m)
            + vec("s", 6) + vec("omega", n) + vec("r", 6) + vec("r_p", 6) + ["track_err"]
            + ["x_sl", "y_sl"] + vec("active", n) + ["fault"])


def log_row(t: float, q: np.ndarray, s: np.ndarray, omega: np.ndarray, r: np.ndarray, r_p: np.ndarray,
            s_l: np.ndarray, active: np.ndarray, fault: float) -> np.ndarray:
    """One row in log_columns order; the tracking error is |r_p - r| of the given r [m]."""
    return np.concatenate([[t], q, s, omega, r, r_p, [np.linalg.norm(r_p - r)], s_l[:2], active,
                           np.atleast_1d(fault)])


@dataclass
class RunLog:
    """Row k holds the state at t_k = k h, the measurement, r_p(t_k), the omega computed there
    (applied over [t_k, t_k + h]; the last row's omega is computed but not applied) and the
    step's fault code (FAULT_* bits of pcvcc.controller.step; 0 when healthy)."""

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
