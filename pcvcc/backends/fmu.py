"""The FMU backend: the controller exported as an FMI 2.0 Co-Simulation FMU, co-simulated by
fmpy's FMU2Slave against the Python plant.

generate (only changed files are rewritten) -> export the FMU (codegen/fmu.py, rebuilt only
when an input changed) -> the master loop below. Each communication point t_n (every k
periods) the master reads the world (pcvcc.tasks.world: the run's plant, sensors and delay
line), sets the reading and its seq, and calls doStep(t_n, k h); the world then holds the FMU's
omega over [t_n, t_n + k h], period by period; the log holds the true state. The task's path is
the FMU's built-in one (parameter `task`), so the FMU runs the same generated path as the C harness. The semantics of a doStep
are firmware_sim/fmu2.c's, which pcvcc.backends.python.run_python(..., hold=k) repeats in
Python; one log row per communication point, the same columns as the other backends.

A doStep that returns fmi2Discard (a stopping fault: omega = 0) ends the run there, its row
logged: FMI leaves the instance in "step failed", from which only a rollback continues.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from pcvcc.backends.c import generate_for
from pcvcc.backends.python import Progress
from pcvcc.backends.setup import TaskSetup
from pcvcc.codegen.fmu import FmuResult, export_fmu
from pcvcc.codegen.fmu_xml import fmu_guid
from pcvcc.controller.params import ParamLayout
from pcvcc.errors import PcvccError
from pcvcc.physics.worlds import make_world
from pcvcc.tasks.log import RunLog, log_row
from pcvcc.tasks.plant import Plant


def prepare_fmu(setup: TaskSetup, *, generated_root: Path | None = None,
                fmu_path: Path | None = None) -> tuple[Path, FmuResult]:
    """Generate (if anything changed) and export the FMU of the model that runs `setup`.

    Args:
        setup: the resolved task; its config and period pick the model (another --rate is
            another model, as for the C backend).
        generated_root: folder of the model folders (default: generated/ for the default config).
        fmu_path: the .fmu (default: build/fmu/<name>.fmu).

    Returns:
        The model's generated folder and the export.
    """
    gen_dir, _ = generate_for(setup, generated_root)
    return gen_dir, export_fmu(gen_dir, fmu_path, name=gen_dir.name)


class _Messages:
    """The FMU's log messages, kept (fmpy's logger callback type)."""

    def __init__(self) -> None:
        self.lines: list[tuple[int, str, str]] = []

    def __call__(self, env, instance, status, category, message) -> None:
        self.lines.append((int(status), category.decode(errors="replace") if category else "",
                           message.decode(errors="replace") if message else ""))

    def text(self) -> str:
        return "\n".join(f"  [{cat}] {msg}" for _, cat, msg in self.lines[-5:])


def run_fmu(setup: TaskSetup, *, hold: int = 1, progress: Progress | None = None,
            generated_root: Path | None = None, fmu_path: Path | None = None,
            fmu: Path | None = None) -> RunLog:
    """Co-simulate the task: fmpy's FMU2Slave runs the FMU, the Python plant closes the loop.

    Args:
        setup: the resolved task.
        hold: periods per communication step (>= 1).
        progress: called as progress(n, total) now and then.
        generated_root: see `prepare_fmu`.
        fmu_path: see `prepare_fmu`.
        fmu: an FMU to run as it is, not exported here (e.g. one rebuilt by `fmpy compile`); its
            GUID must be the generated model's.

    Returns:
        The log, one row per communication point; meta["fmu"] holds the FMU's path and GUID,
        meta["stopped"] the fault message when a doStep returned fmi2Discard.
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.fmi2 import defaultCallbacks
    from fmpy.fmi1 import FMICallException

    if not (isinstance(hold, (int, np.integer)) and hold >= 1):
        raise PcvccError(f"hold must be a whole number of periods >= 1, got {hold!r}", value=hold)
    hold = int(hold)
    if fmu is None:
        gen_dir, exported = prepare_fmu(setup, generated_root=generated_root, fmu_path=fmu_path)
    else:
        gen_dir, _ = generate_for(setup, generated_root)
    resolved = json.loads((gen_dir / f"{gen_dir.name}_resolved.json").read_text())
    task_index = 1 + [t["name"] for t in resolved["tasks"]].index(setup.task.name)
    md = read_model_description(str(exported.path if fmu is None else fmu))
    if fmu is not None:
        if md.guid != fmu_guid(resolved):
            raise PcvccError(f"{fmu} is not an FMU of model {gen_dir.name!r} as generated now (GUID {md.guid}, "
                             f"expected {fmu_guid(resolved)})", value=str(fmu))
        exported = FmuResult(path=Path(fmu).resolve(), model_identifier=md.coSimulation.modelIdentifier,
                             guid=md.guid, rebuilt=False)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    block = lambda name, n: [vr[f"{name}[{i + 1}]"] for i in range(n)]  # noqa: E731
    m, nq, n_omega = setup.config.m, len(setup.q0), setup.config.n_omega
    vr_q, vr_s, vr_omega, vr_active = block("q", nq), block("s", 6), block("omega", n_omega), block("active", n_omega)
    vr_p = [vr[name] for name in ParamLayout.for_arms(m).scalar_names()]
    messages = _Messages()
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(messages)
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory
    plant = Plant(setup.config)
    h = setup.h
    n_comm = setup.steps // hold
    unzipdir = extract(str(exported.path), unzipdir=tempfile.mkdtemp(prefix="pcvcc-fmu-"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="pcvcc")
    rows, stopped = [], None
    try:
        try:
            slave.instantiate(callbacks=callbacks)
        except Exception as exc:  # fmpy raises a plain Exception when fmi2Instantiate returns NULL
            raise PcvccError(f"cannot instantiate the FMU {exported.path}: {exc}\n{messages.text()}") from exc
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setInteger([vr["task"], vr["solver"]], [task_index, 0])
        slave.setReal(vr_p, [float(v) for v in setup.params])
        slave.exitInitializationMode()
        world = make_world(setup.config, setup.plant, setup.q0)
        for n in range(n_comm + 1):
            t_n = n * hold * h
            q_meas, seq = world.read()
            q = world.q
            r, s_l = world.truth(plant)
            r_p = np.asarray(setup.path(t_n)[0]).ravel()
            s = np.array(slave.getReal(vr_s))  # the state the step at t_n starts from
            slave.setReal(vr_q, [float(v) for v in q_meas])
            slave.setInteger([vr["seq"]], [seq])
            try:
                slave.doStep(currentCommunicationPoint=t_n, communicationStepSize=hold * h)
            except FMICallException as exc:
                if exc.status != 2:  # fmi2Discard: a stopping fault, the outputs are valid
                    raise
                stopped = messages.lines[-1][2] if messages.lines else "fmi2Discard"
            omega = np.array(slave.getReal(vr_omega))
            active = np.array(slave.getInteger(vr_active), dtype=float)
            fault = float(slave.getInteger([vr["fault"]])[0])
            rows.append(log_row(t_n, q, s, omega, r, r_p, s_l, active, fault))
            if stopped is not None:
                break
            if n < n_comm:
                world.advance(omega, h, hold)
            if progress is not None and (n % 100 == 0 or n == n_comm):
                progress(n, n_comm)
        if stopped is None:
            slave.terminate()
    except FMICallException as exc:
        raise PcvccError(f"the FMU {exported.path} failed: {exc}\n{messages.text()}") from exc
    finally:
        try:
            slave.freeInstance()
        finally:
            shutil.rmtree(unzipdir, ignore_errors=True)
    meta = dict(task=setup.task.name, scheme=setup.scheme, rate_hz=1.0 / h, backend="fmu", plant=setup.plant.name,
                hold=hold,
                comm_step_s=hold * h,
                fmu=dict(path=str(exported.path), guid=exported.guid, rebuilt=exported.rebuilt))
    if stopped is not None:
        meta["stopped"] = stopped
    return RunLog(m=m, data=np.array(rows), meta=meta)

