"""The run log: log.npz keeps the state, the command and the metrics' columns bit for bit,
reads back by NumPy alone, and a long run keeps every period only for its first minute while
its metrics see every period."""

from __future__ import annotations

import numpy as np

from pcvcc.runs.metrics import run_metrics
from pcvcc.tasks.log import LogBuilder, RunLog, log_columns, read_columns

M = 6


def _log(rows: int, seed: int = 3) -> RunLog:
    """A log of smooth random columns, whole numbers in the whole-number columns."""
    rng = np.random.default_rng(seed)
    cols = log_columns(M)
    data = np.cumsum(rng.normal(size=(rows, len(cols))) * 1e-3, axis=0) + rng.normal(size=len(cols))
    data[:, 0] = np.arange(rows) * 1e-3
    for i, c in enumerate(cols):
        if c.startswith("active[") or c == "fault":
            data[:, i] = rng.integers(-1 if c != "fault" else 0, 2 if c != "fault" else 40, size=rows)
        if c == "track_err":
            data[:, i] = np.abs(data[:, i])
    return RunLog(m=M, data=data, meta={"backend": "c"})


def test_the_npz_log_is_lossless_but_for_the_hand_points_and_numpy_reads_it(tmp_path):
    log = _log(2000)
    log.write(tmp_path / "log.npz")
    back = RunLog.read(tmp_path / "log.npz")
    cols = log.columns
    assert back.m == M and back.columns == cols and back.meta == {"backend": "c"}
    lossy = [i for i, c in enumerate(cols) if c.startswith(("r[", "r_p["))]
    exact = [i for i in range(len(cols)) if i not in lossy]
    assert np.array_equal(back.data[:, exact].view(np.uint64), log.data[:, exact].view(np.uint64))
    assert np.array_equal(back.data[:, lossy], log.data[:, lossy].astype(np.float32).astype(np.float64))
    # the README's NumPy-only line, and every column by name
    z = np.load(tmp_path / "log.npz")
    f64 = np.ascontiguousarray(z["float64"]).view("<f8")[..., 0]
    names = list(z["float64_columns"])
    assert np.array_equal(f64[:, names.index("theta_l[3]")], log.col("theta_l[3]"))
    assert list(read_columns(tmp_path / "log.npz")) == cols
    log.write_csv(tmp_path / "log.csv")
    assert np.array_equal(RunLog.read(tmp_path / "log.csv").data, log.data)


def test_a_long_log_keeps_its_first_span_and_then_every_nth_row_with_metrics_over_every_row():
    full = _log(5003)
    builder = LogBuilder(M, 1e-3, full_s=1.0, rate_hz=10.0)
    for chunk in np.array_split(full.data, 7):
        builder.add(chunk)
    kept = builder.log()
    k = np.rint(kept.col("t") / 1e-3).astype(int)
    assert list(k[:1000]) == list(range(1000)) and set(np.diff(k[1000:-1])) == {100} and k[-1] == 5002
    from pcvcc.config import load_config

    task = load_config().task("ok-straight")
    a, b = run_metrics(kept, task), run_metrics(full, task)    # maxima, counts, chatter: every row
    # the chatter is a sum taken chunk by chunk: equal to rounding, the rest exactly
    assert abs(a.pop("chatter_rms") - b.pop("chatter_rms")) <= 1e-12 * b["max_abs_omega"] and a == b
    short = LogBuilder(M, 1e-3, full_s=10.0, rate_hz=10.0)
    short.add(full.data)
    assert np.array_equal(short.log().data, full.data) and short.log().stats is None
