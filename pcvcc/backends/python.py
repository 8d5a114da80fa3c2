"""The Python backend: the CasADi step against the Python world, closed loop.

One loop serves a command held for `hold` periods (1: the harness's loop, one row per period;
k > 1: a controller that steps every k periods, its command designed for the k h it is held). At
each step t_n = n hold h (n = 0 .. steps // hold; with a jittery plant the sum of the true
periods: world.t) the world (pcvcc.tasks.world: the run's plant,
its sensors and delay line) is read; the controller step runs once, told that its command will
be held for `hold` periods (the step's input `hold`); the world holds that command over
[t_n, t_n + hold h], period by period. One log row per step: the true q, r and s_l at t_n
(world.truth: a MuJoCo plant's are its own sites), s as the step got it, the step's omega,
active and fault. firmware_sim/harness/harness.c is this loop in C for hold = 1; firmware_sim/fmu/pcvcc_fmu.c's doStep with output_hold = step for any hold (with the
default, instant, the FMU steps at its own sample instants, each held one period).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from pcvcc.backends.setup import TaskSetup, hold_periods
from pcvcc.controller.ports import step_call
from pcvcc.physics.worlds import make_world
from pcvcc.tasks.log import LogBuilder, RunLog, log_row
from pcvcc.tasks.plant import Plant

Progress = Callable[[int, int], None]


def run_python(setup: TaskSetup, *, progress: Progress | None = None, hold: int = 1,
               steps: int | None = None) -> RunLog:
    """Run the task closed loop (see the module docstring).

    Args:
        setup: the resolved task.
        progress: called as progress(n, total) now and then.
        hold: the periods each command is held (>= 1).
        steps: run only the first `steps` periods (default: the whole task).
    """
    hold = hold_periods(hold)
    plant = Plant(setup.config)
    world = make_world(setup.config, setup.plant, setup.q0)
    h = setup.h
    n_comm = (setup.steps if steps is None else steps) // hold
    every = max(1, 500 // hold)
    s = np.zeros(6)
    mem = setup.initial_memory()
    rows = LogBuilder(setup.config.m, hold * h, setup.config.log_full_s, setup.config.log_rate_hz)
    for n in range(n_comm + 1):
        t = world.t   # n hold h, or the sum of jittered periods: the controller reads the true time
        q_meas, seq, age = world.read()
        q = world.q
        r_p, dr_p, ddr_p = (np.asarray(v).ravel() for v in setup.path(t))
        out = step_call(setup.step, t=t, q=q_meas, age=age, seq=seq, r_p=r_p, dr_p=dr_p, ddr_p=ddr_p, p=setup.params,
                        hold=hold, s=s, mem=mem)
        omega, s_next, mem, fault, active = (out[k] for k in ("omega", "s_next", "mem_next", "fault", "active"))
        r, s_l = world.truth(plant)
        rows.add(log_row(t, q, s, omega, r, r_p, s_l, active, fault))
        if n < n_comm:
            world.advance(omega, h, hold)
            s = s_next
        if progress is not None and (n % every == 0 or n == n_comm):
            progress(n, n_comm)
    meta = dict(task=setup.task.name, scheme=setup.scheme, rate_hz=1.0 / h, backend="python", plant=setup.plant.name)
    if hold != 1:
        meta.update(hold=hold)
    return rows.log(meta)
