"""The FMU backend: the controller exported as an FMI 2.0 or 3.0 Co-Simulation FMU, co-simulated
by fmpy (FMU2Slave or FMU3Slave, through pcvcc.backends.fmu_slave) against the Python plant.

generate (only changed files are rewritten) -> export the FMU (codegen/fmu_export.py, rebuilt only
when an input changed) -> the master loop below, a Gauss-Seidel master with any communication
points t_0 = 0 < t_1 < ... < t_N = T (default: every period). The world (pcvcc.tasks.world: the
run's plant, sensors and delay line) is a sampled plant of period h, like the controller: it is
read once per period and advances period by period, each period with the FMU's output as it was
when the period began (a zero-order hold). At each communication point t_n the master sets the
latest reading and its seq and calls doStep(t_n, t_{n+1} - t_n), inside which the FMU steps at its
sample instants (firmware_sim/fmu/pcvcc_fmu.h); then the world advances over every period that ends
by t_{n+1}. With a communication point at every sample instant (the default, or sub-period steps
that hit them) the run is the C harness's loop bit for bit. A master step of k > 1 whole periods
sets the FMU's output_hold to "step" (this master holds each output over its step): the FMU
then steps once per doStep with the command designed for the k periods, as run_python(hold=k). The task's path is the FMU's built-in
one (parameter `task`), so the FMU runs the same generated path as the C harness.

One log row per communication point, the same columns as the other backends (between the world's
sample instants, the state and path of the last one). With on_fault =
"end" a stopping fault ends the run at its doStep (meta["stopped"]); the default, "continue",
runs to the end with the robot stopped while the fault lasts, as the harness does.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from pcvcc.backends.c import check_task_data, generate_for
from pcvcc.backends.fmu_slave import FmuSlave
from pcvcc.backends.python import Progress
from pcvcc.backends.setup import TaskSetup
from pcvcc.codegen.contract import Resolved
from pcvcc.codegen.fmu_export import export_fmu
from pcvcc.codegen.fmu_layout import TIME_TOLERANCE, fmu_guid
from pcvcc.controller.params import COUNTS, ParamLayout
from pcvcc.errors import ConfigError, PcvccError
from pcvcc.physics.worlds import make_world
from pcvcc.tasks.log import RunLog, log_row
from pcvcc.tasks.noise import JITTER, Random
from pcvcc.tasks.plant import Plant
from pcvcc.tasks.world import jittered_period

ON_FAULT = {"continue": 0, "end": 1}
OUTPUT_HOLD = {"instant": 0, "step": 1, "point": 2}


@dataclass(frozen=True)
class ControllerFmu:
    """The one way a run names its FMU: the model's generated folder (its task table, its GUID)
    and the .fmu, exported here (`prepare_fmu`) or given as it is (`given_fmu`).

    Attributes:
        gen_dir: the model's generated folder.
        path: the .fmu file.
        rebuilt: whether the export (re)wrote it; False for an up-to-date or a given one.
    """

    gen_dir: Path
    path: Path
    rebuilt: bool = False


def prepare_fmu(setup: TaskSetup, *, generated_root: Path | None = None, fmu_path: Path | None = None,
                fmi: int = 2) -> ControllerFmu:
    """Generate (if anything changed) and export the FMU of the model that runs `setup`.

    Args:
        setup: the resolved task; its config and period pick the model (another --rate is
            another model, as for the C backend).
        generated_root: folder of the model folders (default: generated/ for the default config).
        fmu_path: the .fmu (default: build/fmu/<name>.fmu, FMI 3.0 <name>-fmi3.fmu).
        fmi: the FMI version.
    """
    gen_dir, _ = generate_for(setup, generated_root)
    exported = export_fmu(gen_dir, fmu_path, name=gen_dir.name, fmi=fmi)
    return ControllerFmu(gen_dir=gen_dir, path=exported.path, rebuilt=exported.rebuilt)


def given_fmu(setup: TaskSetup, path: Path | str, *, generated_root: Path | None = None) -> ControllerFmu:
    """An FMU to run as it is, not exported here (e.g. one rebuilt by `fmpy compile`); its GUID must
    be the one of the model generated for `setup` (checked when it is run)."""
    gen_dir, _ = generate_for(setup, generated_root)
    return ControllerFmu(gen_dir=gen_dir, path=Path(path).resolve())


def communication_points(setup: TaskSetup, comm_step: float | None = None) -> np.ndarray:
    """The master's communication points t_n = n H from 0 to the task's end T (the last step shorter
    when H does not divide T; within 1e-3 periods counts as dividing it).

    Raises:
        ConfigError: `comm_step` is not a positive, finite number of seconds.
    """
    h, end = setup.h, setup.steps * setup.h
    if comm_step is None:
        return np.arange(setup.steps + 1) * h
    if not (isinstance(comm_step, (int, float)) and np.isfinite(comm_step) and comm_step > 0):
        raise ConfigError(f"communication step {comm_step!r} s must be a positive number of seconds",
                          value=comm_step)
    n = int(np.floor(end / comm_step + TIME_TOLERANCE * h / comm_step))
    points = np.arange(n + 1) * comm_step
    return points if end - points[-1] <= TIME_TOLERANCE * h else np.append(points, end)


def jittered_points(setup: TaskSetup) -> np.ndarray:
    """The instants a jittery plant's periods end at (pcvcc.tasks.world.World.advance draws them
    from the same stream, in the same order and arithmetic): the master steps the FMU there, each
    doStep one period of its true length."""
    jitter, f, h = Random(setup.plant.seed, JITTER), setup.plant.period_jitter, setup.h
    points, t = [0.0], 0.0
    for _ in range(setup.steps):
        t += jittered_period(h, f, jitter)
        points.append(t)
    return np.array(points)


def output_hold_for(setup: TaskSetup, points: np.ndarray) -> str:
    """What this master does with the FMU's outputs: it holds each over its communication step (the
    world advances with the output as it was when the period began). So when every step is a whole
    number of periods and some are longer than one, the FMU is told "step" (one command per doStep,
    designed for its length); otherwise "instant" (it steps at every sample instant)."""
    periods = np.diff(points) / setup.h
    whole = np.all(np.abs(periods - np.round(periods)) <= TIME_TOLERANCE) and np.all(np.round(periods) >= 1)
    return "step" if whole and np.any(np.round(periods) > 1) else "instant"


def _settings(setup: TaskSetup, task_index: int, on_fault: str, output_hold: str) -> dict:
    """The FMU's parameters for the run, by variable name (the counts as Integers)."""
    out: dict = {"task": task_index, "solver": 0, "on_fault": ON_FAULT[on_fault],
                 "output_hold": OUTPUT_HOLD[output_hold]}
    for f in ParamLayout.for_arms(setup.config.m).fields:
        values = setup.params[f.offset:f.offset + f.size]
        out[f.name] = int(values[0]) if f.name in COUNTS else values
    return out


class _Messages:
    """The FMU's log messages, kept."""

    def __init__(self) -> None:
        self.lines: list[tuple[int, str, str]] = []

    def __call__(self, status: int, category: str, message: str) -> None:
        self.lines.append((status, category, message))

    def text(self) -> str:
        return "\n".join(f"  [{cat}] {msg}" for _, cat, msg in self.lines[-5:])


def master_points(setup: TaskSetup, comm_step: float | None = None, comm_points: Sequence[float] | None = None,
                  output_hold: str | None = None) -> tuple[np.ndarray, str]:
    """The master's communication points and the FMU's output_hold for them (see run_fmu).

    Raises:
        ConfigError: points that do not increase from 0, an unknown output_hold, or a step or hold
            given for a plant that jitters its periods.
    """
    if setup.plant.period_jitter > 0:
        if comm_step is not None or comm_points is not None or output_hold not in (None, "point"):
            raise ConfigError(f"plant {setup.plant.name!r} jitters its periods (period_jitter): its periods are the "
                              "communication steps (output_hold = point); give no --comm-step or --output-hold",
                              value=setup.plant.name)
        # a master loop that jitters: one doStep per true period, the FMU stepping at each point
        return jittered_points(setup), "point"
    if comm_points is not None:
        points = np.asarray(comm_points, dtype=float)
        if points.ndim != 1 or len(points) < 2 or points[0] != 0.0 or not np.all(np.diff(points) > 0):
            raise ConfigError("communication points must increase from 0", value=list(points[:3]))
    else:
        points = communication_points(setup, comm_step)
    if output_hold is None:
        return points, output_hold_for(setup, points)
    if output_hold not in OUTPUT_HOLD:
        raise ConfigError(f"unknown output_hold {output_hold!r}", value=output_hold, allowed=tuple(OUTPUT_HOLD))
    return points, output_hold


def run_fmu(setup: TaskSetup, fmu: ControllerFmu | None = None, *, comm_step: float | None = None,
            comm_points: Sequence[float] | None = None, on_fault: str = "continue", output_hold: str | None = None,
            progress: Progress | None = None) -> RunLog:
    """Co-simulate the task: fmpy runs the FMU, the Python plant closes the loop.

    Args:
        setup: the resolved task.
        fmu: the FMU to run (default: prepare_fmu(setup), FMI 2.0); its task table is checked
            against the setup and its GUID against the generated model's.
        comm_step: the master's communication step [s], any positive value (default: one period).
        comm_points: the communication points themselves, from 0 to T, increasing (instead of
            comm_step).
        on_fault: "continue" (the FMU's default) or "end" (the run ends at a stopping fault).
        output_hold: the FMU's output_hold, "instant" or "step" (default: output_hold_for the
            points: "step" for whole-period steps longer than one period).
        progress: called as progress(n, total) now and then.

    Returns:
        The log, one row per communication point; meta["fmu"] holds the FMU's path and GUID,
        meta["stopped"] the message of a run the FMU ended.
    """
    if on_fault not in ON_FAULT:
        raise ConfigError(f"unknown on_fault {on_fault!r}", value=on_fault, allowed=tuple(ON_FAULT))
    points, output_hold = master_points(setup, comm_step, comm_points, output_hold)
    fmu = fmu if fmu is not None else prepare_fmu(setup)
    check_task_data(fmu.gen_dir / f"{fmu.gen_dir.name}_resolved.json", setup)
    resolved = Resolved.load(fmu.gen_dir / f"{fmu.gen_dir.name}_resolved.json")
    task_index = 1 + [t.name for t in resolved.tasks].index(setup.task.name)
    messages = _Messages()
    with FmuSlave(fmu.path, logger=messages, logging_on=True) as slave:
        if slave.guid != fmu_guid(resolved, slave.fmi):
            raise PcvccError(f"{fmu.path} is not an FMU of model {fmu.gen_dir.name!r} as generated now (GUID "
                             f"{slave.guid}, expected {fmu_guid(resolved, slave.fmi)})", value=str(fmu.path))
        from fmpy.fmi1 import FMICallException

        slave.set_debug_logging(False, ["logCalls"])   # FMI 3.0's loggingOn enables it: not every call
        try:
            slave.start(0.0, _settings(setup, task_index, on_fault, output_hold))
            rows, stopped = _cosimulate(setup, slave, points, output_hold, messages, progress)
            if not slave.ended:
                slave.terminate()
        except FMICallException as exc:
            raise PcvccError(f"the FMU {fmu.path} failed: {exc}\n{messages.text()}") from exc
        fmi, guid = slave.fmi, slave.guid
    meta = dict(task=setup.task.name, scheme=setup.scheme, rate_hz=1.0 / setup.h, backend="fmu",
                plant=setup.plant.name, fmi=fmi, comm_points=len(points), output_hold=output_hold,
                fmu=dict(path=str(fmu.path), guid=guid, rebuilt=fmu.rebuilt))
    if comm_points is None:
        meta["comm_step_s"] = setup.h if comm_step is None else float(comm_step)
    if stopped is not None:
        meta["stopped"] = stopped
    return RunLog(m=setup.config.m, data=np.array(rows), meta=meta)


def _cosimulate(setup: TaskSetup, slave: FmuSlave, points: np.ndarray, output_hold: str, messages: _Messages,
                progress: Progress | None) -> tuple[list[np.ndarray], str | None]:
    """The master loop over the communication points: the world read and set into the FMU, a
    doStep, the command applied over every period that ends by the next point. Returns the log
    rows and the message of a run the FMU ended (None when it ran to the end)."""
    plant = Plant(setup.config)
    h, n_omega = setup.h, setup.config.n_omega
    tol = TIME_TOLERANCE * h
    jittery = setup.plant.period_jitter > 0
    world = make_world(setup.config, setup.plant, setup.q0)
    k_world, k_read = 0, -1
    # the outputs at T: one more doStep, as long as the last (output_hold = step: as it designs them)
    tail = float(points[-1] - points[-2]) if output_hold == "step" else h
    rows = []
    for n, t_n in enumerate(points):
        if k_read != k_world:   # the sensor samples once per period
            q_meas, seq, age = world.read()
            k_read = k_world
        q = world.q
        # the plant is sampled: between its instants a row holds the last instant's state and path
        r_p = np.asarray(setup.path(world.t if jittery else k_world * h)[0]).ravel()
        s = slave.get("s", 6)   # the state the step at t_n starts from
        slave.set("q", q_meas)
        slave.set("seq", seq)
        slave.set("age", age)
        last = n + 1 == len(points)
        slave.do_step(float(t_n), tail if last else float(points[n + 1] - t_n))
        omega = slave.get("omega", n_omega)
        r, s_l = world.truth(plant)   # a MuJoCo plant's are its own sites
        rows.append(log_row(t_n, q, s, omega, r, r_p, s_l, slave.get("active", n_omega),
                            float(slave.get("fault")[0])))
        if slave.ended:
            return rows, messages.lines[-1][2] if messages.lines else "the FMU ended the run"
        if not last and jittery:   # the period that ends at the next point, of its true length
            world.advance(omega, h, 1)
            k_world += 1
        elif not last:   # every period that ends by the next point, the command held
            while (k_world + 1) * h <= points[n + 1] + tol:
                world.advance(omega, h, 1)
                k_world += 1
        if progress is not None and (n % 100 == 0 or last):
            progress(n, len(points) - 1)
    return rows, None
