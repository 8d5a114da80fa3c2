"""A run's figures: Table 2's six columns and the rest of the results JSON, in SI units."""

from __future__ import annotations

import numpy as np

from pcvcc.config.schema import Task
from pcvcc.controller.faults import FAULT_BITS
from pcvcc.tasks.log import RunLog

# Table 2 of the paper, PCVCC row and VOA [5] row: the figures to beat.
TABLE2_KEYS = ("x_sl_err", "y_sl_err", "max_abs_mu", "theta_l_err", "theta_r_err", "max_track_err")
TABLE2_HEADERS = ("|x_sl(T)-x_p| [m]", "|y_sl(T)-y_p| [m]", "max|mu| [rad]",
                  "|th_l(T)-th_lp| [rad]", "|th_r(T)-th_rp| [rad]", "max|r_p-r| [m]")
PAPER_PCVCC = dict(zip(TABLE2_KEYS, (6.08e-6, 9.35e-5, 1.14e-2, 1.11e-4, 1.00e-4, 3.25e-6)))
PAPER_VOA = dict(zip(TABLE2_KEYS, (2.14e-2, 7.24e-2, 3.04e-1, 1.59e-1, 1.63e-1, 6.23e-3)))


def chatter_rms(omega: np.ndarray) -> float:
    """The largest, over the channels, RMS of a command's change from one row to the next [rad/s]."""
    if len(omega) < 2:
        return 0.0
    return float(np.sqrt(np.mean(np.diff(omega, axis=0) ** 2, axis=0)).max())


def fault_summary(fault: np.ndarray) -> tuple[int, dict[str, int]]:
    """The fault bits a run ever raised (OR over its rows), and the rows each bit was set in."""
    codes = fault.astype(np.int64)
    return int(np.bitwise_or.reduce(codes)) if len(codes) else 0, \
        {name: int(np.count_nonzero(codes & bit)) for name, bit in FAULT_BITS.items()}


def run_metrics(log: RunLog, task: Task) -> dict[str, float]:
    """The figures of one run, read at the last logged instant T. The log holds the true state
    (whatever the controller was told), so every figure is on the true state."""
    tg = task.target
    theta_l, theta_r = log.block("theta_l"), log.block("theta_r")
    track = log.col("track_err")
    x_sp, y_sp = log.col("x_sp"), log.col("y_sp")
    bits, per_bit = fault_summary(log.col("fault"))
    return dict(
        x_sl_err=float(abs(log.col("x_sl")[-1] - tg.x_p)),
        y_sl_err=float(abs(log.col("y_sl")[-1] - tg.y_p)),
        max_abs_mu=float(np.max(np.abs(log.col("mu")))),
        theta_l_err=float(np.linalg.norm(theta_l[-1] - np.asarray(tg.theta_lp))),
        theta_r_err=float(np.linalg.norm(theta_r[-1] - np.asarray(tg.theta_rp))),
        max_track_err=float(np.max(track)),
        final_track_err=float(track[-1]),
        max_abs_omega=float(np.max(np.abs(log.block("omega")))),
        max_sp_travel=float(np.max(np.hypot(x_sp - x_sp[0], y_sp - y_sp[0]))),
        final_sp_offset=float(np.hypot(x_sp[-1] - x_sp[0], y_sp[-1] - y_sp[0])),
        final_mu=float(log.col("mu")[-1]),
        chatter_rms=chatter_rms(log.block("omega")),
        bound_share=float(np.mean(np.any(log.block("active") != 0, axis=1))),
        fault_bits=bits, fault_periods=per_bit,
    )


def format_table(rows: list[tuple[str, dict[str, float]]]) -> str:
    """Table 2's six columns, one line per (label, metrics)."""
    width = max(len(label) for label, _ in rows) + 2
    head = "".ljust(width) + "  ".join(h.rjust(22) for h in TABLE2_HEADERS)
    lines = [head]
    for label, mt in rows:
        lines.append(label.ljust(width) + "  ".join(f"{mt[k]:22.3e}" for k in TABLE2_KEYS))
    return "\n".join(lines)
