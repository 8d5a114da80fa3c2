"""The step's memory between periods (besides the DNN's s): what the estimator, the command shaping
and the monitors carry from one call to the next. Zeros at the start; the layout is defined once
here and read by the step, the generated header, the runtime (which carries it), the FMU's state
check and the backends."""

from __future__ import annotations

from pcvcc.layout import Layout

# name, size ("n" = 2 + 2m velocities, "nq" = 5 + 2m configuration, "hist" = (max_delay - 1) x nq),
# unit, description
_FIELDS: tuple[tuple[str, str, str, str], ...] = (
    # the estimator (pcvcc.controller.estimator)
    ("readings", "1", "1", "fresh readings taken in so far (counted up to READINGS_CAP)"),
    ("last_seq", "1", "1", "the sequence counter of the last reading"),
    ("stale", "1", "1", "periods since the reading was fresh"),
    ("t_prev", "1", "s", "the time of the previous call"),
    ("bias", "nq", "", "each entry's estimated rate shortfall: the pose's slip [m/s, rad/s], the servos' sag [rad/s]"),
    ("v_est", "n", "rad/s", "the servos' velocities at the previous call, by the lag model"),
    ("q_est", "nq", "", "the estimate of the configuration at the previous call"),
    ("q_moved", "hist", "", "the history, newest first: what the estimate moved by from each call before the previous "
     "one (2, 3, ... periods back) to the previous call (a correction moves them all alike)"),
    ("mis_taken", "n", "rad/s", "each servo's modelled velocity as the estimate has taken it in, smoothed by its gain "
     "(the mismatch monitor's regressor, pcvcc.controller.monitor_design)"),
    # the command shaping (pcvcc.controller.command)
    ("u_prev", "n", "rad/s", "the command of the previous period (what the servos were given)"),
    ("ramping", "1", "1", "periods the command still ramps back after a stop"),
    ("v_ff", "n", "rad/s", "the feed-forward's own lag-model velocity: what its part of the commands made of the servos"),
    # the monitors (pcvcc.controller.monitors)
    ("lost", "1", "1", "periods the tracking error has stayed above track_lost_m"),
    ("osc", "n", "1", "each command's oscillation score: its reversals of large changes per period, smoothed"),
    ("osc_dir", "n", "1", "the direction of each command's last change larger than osc_step: +1, -1 (0 before the first)"),
    ("innov", "1", "1", "the innovation score: the largest squared normalised innovation, smoothed"),
    ("lost_latched", "1", "1", "1 once tracking was lost: the robot stays stopped"),
    ("osc_latched", "1", "1", "1 once an oscillation was flagged: the robot stays stopped"),
    ("innov_latched", "1", "1", "1 once the readings disagreed with the estimate: the robot stays stopped"),
    ("step_wheels", "1", "rad/s", "the gap to their commands a wheel servo slower than told may still have"),
    ("step_joints", "1", "rad/s", "... a joint servo"),
    ("mis_innov", "n", "rad", "each servo's innovation, smoothed (the mismatch monitor)"),
    ("mis_phi", "n", "rad/s", "each servo's lag regressor phi, smoothed alike"),
    ("mis_latched", "1", "1", "1 once the servos' model was flagged wrong: the robot stays stopped"),
)
LATCHES = ("lost_latched", "osc_latched", "innov_latched", "mis_latched")
COUNTERS = ("readings", "stale", "lost", "ramping")   # whole numbers >= 0 (checked on an FMU state's restore)

READINGS_CAP = 1e6   # beyond this the count only says "settled"; it stays exact in float too (< 2^24)


def memory_layout(m: int, max_delay: int) -> Layout:
    """The memory of a step for arms of m joints told delays of up to max_delay periods."""
    n, nq = 2 + 2 * m, 5 + 2 * m
    return Layout.of(_FIELDS, {"1": 1, "n": n, "nq": nq, "hist": max(0, max_delay - 1) * nq})
