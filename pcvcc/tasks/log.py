"""A run's log: one row per control instant, named columns, stored compactly (log.npz) or as CSV.

The file (LOG_FORMAT): a NumPy .npz archive whose entries are bzip2-compressed, read by
`np.load` as it is. Its columns are grouped by how they are stored:

- `float64`: the state, the command and what the metrics read (t, q, s, omega, |r_p - r|, x_sl,
  y_sl), lossless: the C and Python runs are compared bit for bit on them. Stored as an (n, k, 8) uint8 array in Fortran order, i.e. each
  byte of every value in one plane, which compresses smooth doubles 20 % better than their plain
  bytes; `np.ascontiguousarray(z["float64"]).view("<f8")[..., 0]` is the (n, k) float64 array.
- `float32`: the hand points r and r_p as float32, the same byte planes (n, k, 4): on the kinematic
  plants they are functions of q and t (the forward kinematics and the path), recomputed exactly
  by whoever needs their last bits; float32 keeps them to 6e-8 m at 1 m, and the tracking error
  itself is logged exactly in its own column. (They are a quarter of the columns; as doubles
  they would take a 10 s run's folder past 3 MB.)
- `int16`: the bound flags and the fault code (whole numbers), as they are.

with `<group>_columns` the names of each group's columns and `columns` all names in log order.
read_columns gives every column by name (pandas: `pd.DataFrame(read_columns(path))`).

A long run keeps every period for config.log_full_s and then config.log_rate_hz rows a second
(LogBuilder); its metrics are computed over every period all the same (PeriodStats).
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from pcvcc.files import atomic_path, write_text

LOG_FORMAT = "pcvcc-log-1"
_EXACT = ("t", "x_sp", "y_sp", "mu", "phi_l", "phi_r", "theta_l", "theta_r", "s", "omega", "track_err", "x_sl", "y_sl")
_WHOLE = ("active", "fault")
_GROUPS = (("float64", "<f8"), ("float32", "<f4"), ("int16", "<i2"))
_CHUNK_ROWS = 4096  # rows a LogBuilder gathers before it takes them in (numpy works on chunks)
_FAULT_BITS = 16   # the fault code's bits counted (pcvcc.controller.faults names them)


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


def _group_of(column: str) -> str:
    base = column.split("[", 1)[0]
    return "float64" if base in _EXACT else "int16" if base in _WHOLE else "float32"


def log_row(t: float, q: np.ndarray, s: np.ndarray, omega: np.ndarray, r: np.ndarray, r_p: np.ndarray,
            s_l: np.ndarray, active: np.ndarray, fault: float) -> np.ndarray:
    """One row in log_columns order, by the generated row's Function (so C and Python rows agree to
    the bit, the tracking error |r_p - r| included) [m]."""
    m = (np.size(q) - 5) // 2
    if m not in _ROW:
        _ROW[m] = log_function(m)
    return np.asarray(_ROW[m](t, q, s, omega, r, r_p, np.asarray(s_l)[:2], active, fault)).ravel()


@dataclass
class PeriodStats:
    """What a run's metrics need from every period, gathered chunk by chunk (a long run's log
    keeps only some rows). Lengths in m, angles in rad, rates in rad/s.

    Attributes:
        rows: periods seen.
        max_track_err: largest |r_p - r|, and t_max_track_err its time [s].
        max_abs_mu: largest |mu|; max_abs_omega: largest |omega| entry.
        max_sp_travel: largest distance of s_p from its first position.
        bound_rows: periods with some omega on a bound.
        fault_bits: OR of the fault codes; bit_periods: the periods bit i was set in, per bit.
        chatter_sq: per channel, the sum of squared changes of omega between periods.
    """

    rows: int = 0
    max_track_err: float = 0.0
    t_max_track_err: float = 0.0
    max_abs_mu: float = 0.0
    max_abs_omega: float = 0.0
    max_sp_travel: float = 0.0
    bound_rows: int = 0
    fault_bits: int = 0
    bit_periods: np.ndarray = field(default_factory=lambda: np.zeros(_FAULT_BITS, dtype=np.int64))
    chatter_sq: np.ndarray | None = None
    _first_sp: np.ndarray | None = None
    _last_omega: np.ndarray | None = None

    def add(self, log: "RunLog") -> None:
        """Take the rows of `log` (the next chunk of the run)."""
        if not len(log.data):
            return
        track, omega = log.col("track_err"), log.block("omega")
        sp = np.c_[log.col("x_sp"), log.col("y_sp")]
        if self._first_sp is None:
            self._first_sp, self.chatter_sq = sp[0].copy(), np.zeros(omega.shape[1])
        k = int(np.argmax(track))
        if self.rows == 0 or track[k] > self.max_track_err:
            self.max_track_err, self.t_max_track_err = float(track[k]), float(log.col("t")[k])
        self.max_abs_mu = max(self.max_abs_mu, float(np.max(np.abs(log.col("mu")))))
        self.max_abs_omega = max(self.max_abs_omega, float(np.max(np.abs(omega))))
        self.max_sp_travel = max(self.max_sp_travel, float(np.max(np.hypot(*(sp - self._first_sp).T))))
        self.bound_rows += int(np.count_nonzero(np.any(log.block("active") != 0, axis=1)))
        codes = log.col("fault").astype(np.int64)
        self.fault_bits |= int(np.bitwise_or.reduce(codes))
        self.bit_periods += np.count_nonzero(codes[:, None] & (1 << np.arange(_FAULT_BITS)), axis=0)
        chained = omega if self._last_omega is None else np.vstack([self._last_omega, omega])
        self.chatter_sq += np.sum(np.diff(chained, axis=0) ** 2, axis=0)
        self._last_omega = omega[-1].copy()
        self.rows += len(log.data)

    @property
    def chatter_rms(self) -> float:
        """The largest, over the channels, RMS of omega's change from one period to the next."""
        return float(np.sqrt(self.chatter_sq / (self.rows - 1)).max()) if self.rows > 1 else 0.0

    @classmethod
    def of(cls, log: "RunLog") -> "PeriodStats":
        stats = cls()
        stats.add(log)
        return stats


@dataclass
class RunLog:
    """Row k holds the state at t_k = k h (a long run's log: see LogBuilder), the measurement, r_p(t_k), the omega computed there
    (applied over [t_k, t_k + h]; the last row's omega is computed but not applied) and the
    step's fault code (FAULT_* bits of pcvcc.controller.faults; 0 when healthy)."""

    m: int
    data: np.ndarray
    meta: dict = field(default_factory=dict)
    stats: PeriodStats | None = None   # over every period, when the rows are only some of them

    @property
    def columns(self) -> list[str]:
        return log_columns(self.m)

    def col(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def block(self, name: str) -> np.ndarray:
        """All columns `name[i]` as a (rows, k) array."""
        idx = [i for i, c in enumerate(self.columns) if c.startswith(name + "[")]
        return self.data[:, idx]

    def write(self, path: Path) -> None:
        """Write the log as LOG_FORMAT (see the module docstring), atomically: a reader never
        sees half a log."""
        names = self.columns
        entries = {"columns": np.array(names), "format": np.array(LOG_FORMAT),
                   "meta": np.array(json.dumps(self.meta, sort_keys=True, default=str))}
        for group, dtype in _GROUPS:
            idx = [i for i, c in enumerate(names) if _group_of(c) == group]
            values = self.data[:, idx].astype(dtype)
            if group != "int16":   # byte planes: (n, k, itemsize) in Fortran order
                values = np.asfortranarray(values.reshape(len(values), len(idx), 1).view(np.uint8))
            entries[group], entries[f"{group}_columns"] = values, np.array([names[i] for i in idx])
        with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_BZIP2) as zf:
            for key, value in entries.items():
                with zf.open(f"{key}.npy", "w", force_zip64=True) as out:
                    np.lib.format.write_array(out, np.asanyarray(value), allow_pickle=False)

    def write_csv(self, path: Path) -> None:
        """Write the log as CSV (every value to 17 digits), atomically."""
        text = io.StringIO()
        text.write(",".join(self.columns) + "\n")
        np.savetxt(text, self.data, delimiter=",", fmt="%.17g")
        write_text(path, text.getvalue())

    @classmethod
    def read(cls, path: Path, m: int | None = None) -> "RunLog":
        """A log written by `write` (.npz) or `write_csv` (.csv); `m` is read from the columns
        when not given."""
        path = Path(path)
        if path.suffix == ".csv":
            names = path.open().readline().strip().split(",")
            return cls.read_csv(path, m if m is not None else _joints_of(names))
        columns = read_columns(path)
        names = list(columns)
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
        data = np.column_stack([columns[c].astype(np.float64) for c in names]) if names else np.zeros((0, 0))
        return cls(m=m if m is not None else _joints_of(names), data=data, meta=meta)

    @classmethod
    def read_csv(cls, path: Path, m: int) -> "RunLog":
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        return cls(m=m, data=data)


def _joints_of(names: list[str]) -> int:
    return sum(1 for c in names if c.startswith("theta_l["))


def read_columns(path: Path | str) -> dict[str, np.ndarray]:
    """Every column of a LOG_FORMAT file by name, in log order (float64, float32 and int16
    arrays as stored)."""
    out: dict[str, np.ndarray] = {}
    with np.load(path) as z:
        if str(z["format"]) != LOG_FORMAT:
            raise ValueError(f"{path} is not a {LOG_FORMAT} file (format {str(z['format'])!r})")
        for group, dtype in _GROUPS:
            values = z[group]
            if group != "int16":
                values = np.ascontiguousarray(values).view(dtype)[..., 0]
            out.update(zip((str(c) for c in z[f"{group}_columns"]), values.T))
        order = [str(c) for c in z["columns"]]
    return {c: out[c] for c in order}


class LogBuilder:
    """A run's log, row by row or chunk by chunk: every row for `full_s`, then one row every
    1 / `rate_hz` (and the last row), with PeriodStats over every row.

    Args:
        m: joints per arm.
        h: the period between rows [s].
        full_s: the span logged at every row [s].
        rate_hz: the rows a second kept after it [1/s].
    """

    def __init__(self, m: int, h: float, full_s: float, rate_hz: float):
        self.m = m
        self.full_rows = int(round(full_s / h))
        self.every = max(1, int(round(1.0 / (rate_hz * h))))
        self.stats = PeriodStats()
        self._kept: list[np.ndarray] = []
        self._last: np.ndarray | None = None
        self._last_kept = False
        self._rows = 0
        self._pending: list[np.ndarray] = []
        self._pending_rows = 0

    def add(self, rows: np.ndarray) -> None:
        """Append a row, or rows (k, columns), in time order."""
        rows = np.atleast_2d(rows)
        self._pending.append(rows)
        self._pending_rows += len(rows)
        if self._pending_rows >= _CHUNK_ROWS:
            self._flush()

    def _flush(self) -> None:
        if not self._pending:
            return
        rows = np.vstack(self._pending)
        self._pending, self._pending_rows = [], 0
        if not len(rows):
            return
        self.stats.add(RunLog(m=self.m, data=rows))
        k = self._rows + np.arange(len(rows))
        keep = (k < self.full_rows) | ((k - self.full_rows) % self.every == 0)
        self._kept.append(rows[keep])
        self._last, self._last_kept = rows[-1], bool(keep[-1])
        self._rows += len(rows)

    def log(self, meta: dict | None = None) -> "RunLog":
        """The kept rows as a RunLog (its stats over every row)."""
        self._flush()
        parts = self._kept + ([self._last[None, :]] if self._last is not None and not self._last_kept else [])
        data = np.vstack(parts) if parts else np.zeros((0, len(log_columns(self.m))))
        decimated = self._rows > self.full_rows and self.every > 1
        meta = dict(meta or {})
        if decimated:
            meta.update(log_rows_full=self.full_rows, log_every=self.every)
        return RunLog(m=self.m, data=data, meta=meta, stats=self.stats if decimated else None)
