"""The Python backend: the CasADi step against the Python plant, closed loop.

One loop serves every communication step of `hold` periods (1: the harness's loop, one row per
period; k > 1: the FMU's doStep of k periods with the measurement held). At each communication
point t_n = n hold h (n = 0 .. steps // hold) the plant is measured; then the controller step
runs at t_n + j h, j = 0 .. hold-1, with that held measurement, the path evaluated at each
internal time, s and mon evolving, and the step's seq advancing every period (the measurement
is fresh at every communication point). The last internal step's omega is held by the plant
over [t_n, t_n + hold h]. One log row per communication point: q, r, r_p and s_l at t_n, s as
the first internal step got it, omega, active and fault of the last internal step.
firmware_sim/harness.c is this loop in C for hold = 1, firmware_sim/fmu2.c's doStep for any.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from pcvcc.backends.setup import TaskSetup
from pcvcc.errors import ConfigError
from pcvcc.tasks.log import RunLog, log_row
from pcvcc.tasks.plant import Plant

Progress = Callable[[int, int], None]


def run_python(setup: TaskSetup, *, progress: Progress | None = None, hold: int = 1) -> RunLog:
    """Run the task closed loop (see the module docstring).

    Args:
        setup: the resolved task.
        progress: called as progress(n, total) now and then.
        hold: communication step in periods (>= 1).
    """
    if not (isinstance(hold, (int, np.integer)) and hold >= 1):
        raise ConfigError(f"hold must be a whole number of periods >= 1, got {hold!r}", value=hold)
    hold = int(hold)
    plant = Plant(setup.config)
    h = setup.h
    n_comm = setup.steps // hold
    every = max(1, 500 // hold)
    q = setup.q0.copy()
    s = np.zeros(6)
    mon = np.zeros(2)
    seq = 0
    rows = []
    for n in range(n_comm + 1):
        k0 = n * hold
        r = plant.measure(q)
        s_row = s
        for j in range(hold):
            t = (k0 + j) * h
            r_p, dr_p = (np.asarray(v).ravel() for v in setup.path(t))
            if j == 0:
                r_p_row = r_p
            seq += 1  # mon starts at zeros: the first fresh seq is 1
            omega, s, mon, fault, _, active, _, _ = (
                np.asarray(v).ravel() for v in setup.step(t, q, s, r_p, dr_p, setup.params, seq, mon))
        rows.append(log_row(k0 * h, q, s_row, omega, r, r_p_row, plant.mount_points(q)[0], active, fault))
        if n < n_comm:
            q = plant.advance_held(q, omega, h, hold)
        if progress is not None and (n % every == 0 or n == n_comm):
            progress(n, n_comm)
    meta = dict(task=setup.task.name, scheme=setup.scheme, rate_hz=1.0 / h, backend="python")
    if hold != 1:
        meta.update(hold=hold, comm_step_s=hold * h)
    return RunLog(m=setup.config.m, data=np.array(rows), meta=meta)
