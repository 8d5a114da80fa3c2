"""The ssp backend: the controller and plant FMUs joined by `pcvcc export-ssp`'s .ssp, run by
libcosim (libcosimpy's CosimExecution.from_ssp_file) with no Python of ours in the loop: this
module only exports the .ssp, starts the engine, steps it and reads what it recorded.

The system's default experiment steps at h/2 from -h/2 (pcvcc.codegen.ssp_export): after the step that
ends at t_k the plant's outputs are its state at t_k, and after the next one the controller's
omega is its command of t_k. One log row per period, the C harness's columns: the true q and r
from the plant FMU, s (as the step at t_k starts from it), omega, active and fault from the
controller FMU, r_p of the task's path at t_k, s_l from the Python plant's geometry.
"""

from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path

import numpy as np

from pcvcc.backends.c import generate_for
from pcvcc.backends.python import Progress
from pcvcc.backends.setup import TaskSetup
from pcvcc.codegen.ssp_export import CONTROLLER, PLANT, export_ssp
from pcvcc.errors import ConfigError, PcvccError
from pcvcc.locations import work_root
from pcvcc.tasks.log import RunLog, log_row
from pcvcc.tasks.plant import Plant


def default_ssp_path(setup: TaskSetup) -> Path:
    """build/ssp/<config>-<task>-<plant>.ssp in the checkout (or the current directory)."""
    return work_root() / "build" / "ssp" / f"{setup.config.name}-{setup.task.name}-{setup.plant.name}.ssp"


def _variables(folder: Path, component: str) -> dict[str, int]:
    from fmpy import read_model_description

    md = read_model_description(str(folder / "resources" / f"{component}.fmu"), validate=False)
    return {v.name: v.valueReference for v in md.modelVariables}


def _execution(folder: Path):
    try:
        import libcosimpy  # noqa: F401
    except ImportError as exc:
        raise PcvccError("the ssp backend runs the system in libcosim: pip install libcosimpy (a test extra)") from exc
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)   # its warnings: the FMI 2.0 Enumerations it ignores
    execution = CosimExecution.from_ssp_file(str(folder))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    return execution, observer, index


def run_ssp(setup: TaskSetup, *, progress: Progress | None = None, ssp: Path | None = None,
            generated_root: Path | None = None, fmu_dir: Path | None = None) -> RunLog:
    """Export the task's .ssp (controller FMU, plant FMU, the plant's parameters) and run it in libcosim.

    Args:
        setup: the resolved task, on a kinematic plant.
        progress: called as progress(k, steps) now and then.
        ssp: the .ssp to write (default: default_ssp_path); generated_root: see pcvcc.backends.c;
        fmu_dir: where the FMUs are exported (default: build/fmu).

    Raises:
        ConfigError: a plant the plant FMU cannot be (a MuJoCo plant), or a scheme other than pcvcc.
        PcvccError: libcosim failed a step.
    """
    if setup.plant.kind != "kinematic":
        raise ConfigError(f"plant {setup.plant.name!r} is a {setup.plant.kind} plant; the plant FMU is the "
                          f"kinematic world", value=setup.plant.name)
    if setup.scheme != "pcvcc":
        raise ConfigError("the ssp backend runs the pcvcc scheme (the controller FMU's)", value=setup.scheme)
    gen_dir, _ = generate_for(setup, generated_root)
    path = export_ssp(setup.config, gen_dir, Path(ssp) if ssp else default_ssp_path(setup), task=setup.task.name,
                      plant=setup.plant.name, fmu_dir=fmu_dir)
    cfg, h = setup.config, setup.h
    nq, n = cfg.nq, cfg.n_omega
    geometry = Plant(cfg)
    rows = []
    with tempfile.TemporaryDirectory(prefix="pcvcc-ssp-") as tmp:
        folder = Path(tmp)
        with zipfile.ZipFile(path) as zf:
            zf.extractall(folder)
        cv, pv = _variables(folder, CONTROLLER), _variables(folder, PLANT)
        execution, obs, index = _execution(folder)
        c, p = index[CONTROLLER], index[PLANT]
        q_vr, r_vr = [pv[f"q[{i + 1}]"] for i in range(nq)], [pv[f"r[{i + 1}]"] for i in range(6)]
        s_vr = [cv[f"s[{i + 1}]"] for i in range(6)]
        o_vr, a_vr = [cv[f"omega[{i + 1}]"] for i in range(n)], [cv[f"active[{i + 1}]"] for i in range(n)]
        for k in range(setup.steps + 1):
            if not execution.step():   # to t_k: the plant's state there, the controller's s before its step
                raise PcvccError(f"libcosim failed the step to t = {k * h:.6f} s of {path}", value=str(path))
            q = np.array(obs.last_real_values(p, q_vr))
            r = np.array(obs.last_real_values(p, r_vr))
            s = np.array(obs.last_real_values(c, s_vr))
            if not execution.step():   # the controller's step at t_k
                raise PcvccError(f"libcosim failed the step at t = {k * h:.6f} s of {path}", value=str(path))
            omega = np.array(obs.last_real_values(c, o_vr))
            active = np.array(obs.last_integer_values(c, a_vr), dtype=float)
            fault = float(obs.last_integer_values(c, [cv["fault"]])[0])
            r_p = np.asarray(setup.path(k * h)[0]).ravel()
            rows.append(log_row(k * h, q, s, omega, r, r_p, geometry.mount_points(q)[0], active, fault))
            if progress is not None and (k % 100 == 0 or k == setup.steps):
                progress(k, setup.steps)
    log = RunLog(m=cfg.m, data=np.array(rows))
    log.meta["ssp"] = str(path)
    return log
