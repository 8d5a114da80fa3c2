"""A run's log: one row per control instant, named columns, written as CSV."""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


def log_columns(m: int) -> list[str]:
    """Column names, 1-based indices in the FMI structured style."""
    n = 2 + 2 * m
    vec = lambda name, k: [f"{name}[{i + 1}]" for i in range(k)]  # noqa: E731
    return (["t", "x_sp", "y_sp", "mu", "phi_l", "phi_r"] + vec("theta_l", m) + vec("theta_r", m)
            + vec("s", 6) + vec("omega", n) + vec("r", 6) + vec("r_p", 6) + ["track_err"]
            + ["x_sl", "y_sl"] + vec("active", n) + ["fault"])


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
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(",".join(self.columns) + "\n")
                np.savetxt(fh, self.data, delimiter=",", fmt="%.17g")
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    @classmethod
    def read_csv(cls, path: Path, m: int) -> "RunLog":
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        return cls(m=m, data=data)
