"""A run's figures: Table 2's six columns and the rest of the results JSON, in SI units."""

from __future__ import annotations

import numpy as np

from pcvcc.config.schema import IDEAL, KINEMATIC, PlantSpec, Task
from pcvcc.controller.faults import FAULT_BITS
from pcvcc.tasks.log import PeriodStats, RunLog

# Table 2 of the paper, PCVCC row and VOA [5] row: the figures to beat.
TABLE2_KEYS = ("x_sl_err", "y_sl_err", "max_abs_mu", "theta_l_err", "theta_r_err", "max_track_err")
TABLE2_HEADERS = ("|x_sl(T)-x_p| [m]", "|y_sl(T)-y_p| [m]", "max|mu| [rad]",
                  "|th_l(T)-th_lp| [rad]", "|th_r(T)-th_rp| [rad]", "max|r_p-r| [m]")
PAPER_PCVCC = dict(zip(TABLE2_KEYS, (6.08e-6, 9.35e-5, 1.14e-2, 1.11e-4, 1.00e-4, 3.25e-6)))
PAPER_VOA = dict(zip(TABLE2_KEYS, (2.14e-2, 7.24e-2, 3.04e-1, 1.59e-1, 1.63e-1, 6.23e-3)))


def paper_applies(task: Task, plant: PlantSpec) -> bool:
    """Whether the paper's Table 2 figures were measured on this kind of run: an "OK" task (one
    stroke, not a repeated one) on the ideal plant (the paper simulates no sensors, no servos, no
    contact)."""
    return task.path.kind == "ok" and task.path.period == 0 and plant.kind == KINEMATIC and plant.name == IDEAL


def run_metrics(log: RunLog, task: Task) -> dict[str, float]:
    """The figures of one run, read at the last logged instant T. The log holds the true state
    (whatever the controller was told), so every figure is on the true state; the maxima, shares
    and counts are over every period (log.stats where the log keeps only some rows). `task` is
    the run's (TaskSetup.task: its joint targets solved with its start)."""
    if not task.initial.solved:
        raise ValueError(f"task {task.name!r}'s start is not solved: pass the run's setup.task")
    tg = task.target
    theta_l, theta_r = log.block("theta_l"), log.block("theta_r")
    st = log.stats if log.stats is not None else PeriodStats.of(log)
    x_sp, y_sp = log.col("x_sp"), log.col("y_sp")
    return dict(
        x_sl_err=float(abs(log.col("x_sl")[-1] - tg.x_p)),
        y_sl_err=float(abs(log.col("y_sl")[-1] - tg.y_p)),
        max_abs_mu=st.max_abs_mu,
        theta_l_err=float(np.linalg.norm(theta_l[-1] - np.asarray(tg.theta_lp))),
        theta_r_err=float(np.linalg.norm(theta_r[-1] - np.asarray(tg.theta_rp))),
        max_track_err=st.max_track_err,
        t_max_track_err=st.t_max_track_err,
        final_track_err=float(log.col("track_err")[-1]),
        max_abs_omega=st.max_abs_omega,
        max_sp_travel=st.max_sp_travel,
        final_sp_offset=float(np.hypot(x_sp[-1] - x_sp[0], y_sp[-1] - y_sp[0])),
        final_mu=float(log.col("mu")[-1]),
        chatter_rms=st.chatter_rms,
        bound_share=st.bound_rows / max(st.rows, 1),
        fault_bits=st.fault_bits,
        fault_periods={name: int(st.bit_periods[int(bit).bit_length() - 1]) for name, bit in FAULT_BITS.items()},
    )


# the terminal table's columns: (key, header, unit); WIDE_KEYS are added with --wide
TABLE_COLUMNS = (("x_sl_err", "|x_sl-x_p|", "[m]"), ("y_sl_err", "|y_sl-y_p|", "[m]"), ("max_abs_mu", "max|mu|", "[rad]"),
                 ("theta_l_err", "|th_l-th_lp|", "[rad]"), ("theta_r_err", "|th_r-th_rp|", "[rad]"),
                 ("max_track_err", "max|r_p-r|", "[m]"))
WIDE_COLUMNS = (("final_track_err", "|r_p-r|(T)", "[m]"), ("max_abs_omega", "max|omega|", "[rad/s]"),
                ("chatter_rms", "chatter", "[rad/s]"), ("max_sp_travel", "s_p travel", "[m]"),
                ("bound_share", "on bounds", "[-]"))
NO_PATH = "(no path)"
_CELL = 13   # characters per figure column


def _cell(metrics: dict, key: str, tracking: bool) -> str:
    if key not in metrics:
        return ""
    if not tracking and "track" in key:
        return NO_PATH
    return f"{metrics[key]:.3e}"


def faults_text(metrics: dict) -> str:
    """The fault bits a run raised, and the periods of each ("0": none)."""
    periods = metrics.get("fault_periods")
    if periods is None:
        return ""
    raised = {name: n for name, n in periods.items() if n}
    return ", ".join(f"{name} {n}" for name, n in raised.items()) if raised else "0"


def format_table(rows: list[tuple[str, dict, bool]], *, wide: bool = False) -> str:
    """Table 2's six columns (with `wide`, the rest of the figures too) and the faults, one line
    per (label, metrics, whether the task has a path); 'T' is the last instant. Without `wide`
    it fits 120 columns."""
    columns = TABLE_COLUMNS + (WIDE_COLUMNS if wide else ())
    width = max(len(label) for label, _, _ in rows) + 2
    head = "".ljust(width) + "".join(h.rjust(_CELL) for _, h, _ in columns) + "  faults"
    units = "".ljust(width) + "".join(u.rjust(_CELL) for _, _, u in columns)
    lines = [head, units]
    for label, mt, tracking in rows:
        cells = "".join(_cell(mt, k, tracking).rjust(_CELL) for k, _, _ in columns)
        lines.append((label.ljust(width) + cells + "  " + faults_text(mt)).rstrip())
    return "\n".join(lines)
