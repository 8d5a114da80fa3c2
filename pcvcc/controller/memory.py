"""The step's memory between periods (besides the DNN's s): what the estimator, the lag model and
the monitors carry from one call to the next. Zeros at the start; the layout is defined once here
and read by the step, the generated header, the runtime (which carries it) and the backends."""

from __future__ import annotations

from pcvcc.layout import Layout

# name, size ("n" = 2 + 2m velocities, "nq" = 5 + 2m configuration, "hist" = max_delay x nq),
# unit, description
_FIELDS: tuple[tuple[str, str, str, str], ...] = (
    ("readings", "1", "1", "fresh measurements taken in so far (counted up to READINGS_CAP)"),
    ("last_seq", "1", "1", "the sequence counter of the last measurement"),
    ("age", "1", "1", "periods since the measurement was fresh"),
    ("lost", "1", "1", "periods the tracking error has stayed above track_lost_m"),
    ("osc", "n", "1", "each command's oscillation score: its reversals of large changes per period, smoothed"),
    ("lost_latched", "1", "1", "1 once tracking was lost: the robot stays stopped"),
    ("osc_latched", "1", "1", "1 once an oscillation was flagged: the robot stays stopped"),
    ("u_prev", "n", "rad/s", "the command of the previous period (what the servos were given)"),
    ("du_last", "n", "rad/s", "the last change of each command larger than osc_step"),
    ("v_est", "n", "rad/s", "the servos' velocities by the lag model"),
    ("q_est", "nq", "", "the configuration this period, predicted by the model"),
    ("q_hist", "hist", "", "the estimates of the previous periods, newest first"),
)


READINGS_CAP = 1e6   # beyond this the count only says "settled"; it stays exact as a double


def memory_layout(m: int, max_delay: int) -> Layout:
    """The memory of a step for arms of m joints told delays of up to max_delay periods."""
    n, nq = 2 + 2 * m, 5 + 2 * m
    return Layout.of(_FIELDS, {"1": 1, "n": n, "nq": nq, "hist": max_delay * nq})
