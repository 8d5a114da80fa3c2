"""One task run end to end: set up, run on a backend, write the log, JSON and figures."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from pcvcc.backends.python import run_python
from pcvcc.backends.setup import TaskSetup, hold_periods, setup_task
from pcvcc.codegen.build import BuildResult
from pcvcc.config.schema import IDEAL, MUJOCO, Config
from pcvcc.errors import ConfigError
from pcvcc.files import write_json
from pcvcc.progress import ProgressBar
from pcvcc.runs.metrics import PAPER_PCVCC, PAPER_VOA, format_table, paper_applies, run_metrics
from pcvcc.runs.prerun import check_path
from pcvcc.tasks.log import RunLog


@dataclass
class RunResult:
    summary: dict
    log: RunLog
    folder: Path
    tracking: bool = True    # the task has a path (not state adjustment)
    paper: bool = False      # the paper's Table 2 was measured on this kind of run

    def title(self) -> str:
        """What ran: task, scheme, plant, backend, rate."""
        sm = self.summary
        return f"{sm['task']} ({sm['scheme']}): {sm['plant']} plant, {sm['backend']} backend, {sm['rate_hz']:g} Hz"

    def table(self, wide: bool = False) -> str:
        """The run's figures under its title; the paper's Table 2 rows beside it where they were
        measured (paper_applies)."""
        rows = [("this run", self.summary, self.tracking)]
        if self.paper:
            rows += [("paper PCVCC (Table 2)", PAPER_PCVCC, True), ("paper VOA [5] (Table 2)", PAPER_VOA, True)]
        return self.title() + "\n" + format_table(rows, wide=wide)


def run_task(config: Config, task_name: str, *, backend: str = "python", scheme: str = "pcvcc",
             rate_hz: float | None = None, out_dir: Path = Path("results"), plots: bool = True,
             progress: bool = True, comm_step: float | None = None, hold: int | None = None, fmi: int = 2,
             output_hold: str | None = None, plant: str = IDEAL, check: bool = True,
             built: BuildResult | None = None, csv: bool = False) -> RunResult:
    """Run `task_name` on `backend` against `plant` and write log.npz (pcvcc.tasks.log's compact
    format; log.csv with `csv`), results.json and the figures
    into <out_dir>/<config name>/<task>-<scheme>-<backend>/, with "-<plant>" for a plant other
    than ideal, "-hold<k>" for a hold of k > 1 periods, "-comm<S>s" for a communication step and
    "-fmi3" for the FMI 3.0 FMU. A MuJoCo plant's run is also drawn as animation.gif
    (pcvcc.physics.render; where no offscreen renderer works, one line on stderr says so).

    `comm_step` [s] (any positive value; default one period) is the "fmu" backend's communication
    step: the FMU steps at its own sample instants inside each (pcvcc.backends.fmu). `hold` (k >= 1,
    default 1) is the "python" backend's: the step runs every k periods, its command designed for
    the k periods it is held (run_python(hold=k)). The "c" harness steps every period only. `fmi`
    (2 or 3) picks the FMU; `output_hold` ("instant" or "step") is the FMU's parameter of that
    name (default: pcvcc.backends.fmu.output_hold_for the communication step). The summary's `final_fault` is the last row's fault code: a run that
    ended with the robot stopped failed.

    `built` is the "c" backend's model as pcvcc.backends.c.prepare built it, for a caller that runs
    many tasks or plants of one config (then it is not generated and built again for each).

    With `check` (the default) the path is first checked by the kinematic pre-run
    (pcvcc.runs.prerun), and a path the robot cannot follow is refused before anything runs.

    Raises:
        PathRefused: the pre-run refused the path (naming why).
        ConfigError: an option the backend does not take.
    """
    setup = setup_task(config, task_name, scheme=scheme, rate_hz=rate_hz, plant=plant)
    _check_backend_options(backend, comm_step=comm_step, hold=hold, fmi=fmi, built=built, output_hold=output_hold)
    hold = hold_periods(hold)
    if backend == "fmu":
        from pcvcc.backends.fmu import communication_points

        communication_points(setup, comm_step)   # a bad step is refused before anything runs
    checked = check_path(config, setup.task, scheme, setup.plant.controller.accel_limit) if check else None
    bar = ProgressBar(f"{task_name} ({backend})") if progress else None
    if backend == "python":
        log = run_python(setup, progress=bar, hold=hold)
    elif backend == "c":
        from pcvcc.backends.c import run_c

        log = run_c(setup, progress=bar, built=built)
    elif backend == "ssp":   # the two FMUs in libcosim, joined by the .ssp (pcvcc.backends.ssp)
        from pcvcc.backends.ssp import run_ssp

        log = run_ssp(setup, progress=bar)
    else:
        from pcvcc.backends.fmu import prepare_fmu, run_fmu

        log = run_fmu(setup, prepare_fmu(setup, fmi=fmi), comm_step=comm_step, output_hold=output_hold,
                      progress=bar)
    summary = _summary(log, setup, config, backend=backend, hold=hold, fmi=fmi)
    if checked is not None:
        summary["prerun"] = checked.to_json()
    # keyed by the config too, so that runs of two robots do not overwrite each other
    folder = Path(out_dir) / config.name / (f"{task_name}-{scheme}-{backend}" + (f"-{plant}" if plant != IDEAL else "")
                                            + (f"-hold{hold}" if hold != 1 else "")
                                            + (f"-comm{comm_step:g}s" if comm_step is not None else "")
                                            + ("-fmi3" if fmi == 3 else "")
                                            + (f"-{output_hold}" if output_hold is not None else ""))
    _write_run(folder, log, summary, setup, config, csv=csv, plots=plots, progress=progress)
    return RunResult(summary=summary, log=log, folder=folder, tracking=setup.task.solver == "tracking",
                     paper=paper_applies(setup.task, setup.plant))


def _check_backend_options(backend: str, *, comm_step: float | None, hold: int | None, fmi: int,
                           built: BuildResult | None, output_hold: str | None) -> None:
    """Each option is one backend's: refuse it for another (ConfigError naming both)."""
    if backend not in ("python", "c", "fmu", "ssp"):
        raise ConfigError(f"unknown backend {backend!r}", value=backend, allowed=("python", "c", "fmu", "ssp"))
    if comm_step is not None and backend != "fmu":
        raise ConfigError(f"--comm-step is the fmu backend's communication step; the {backend} backend steps every "
                          f"period (the python backend's --hold K runs the step designed for K held periods)",
                          value=comm_step)
    if hold is not None and backend != "python":
        raise ConfigError(f"--hold is the python backend's; the {backend} backend steps every period "
                          f"(the fmu backend's --comm-step is the master's step)", value=hold)
    if fmi != 2 and backend != "fmu":
        raise ConfigError(f"--fmi picks the fmu backend's FMU, not the {backend} backend's", value=fmi)
    if built is not None and backend != "c":
        raise ConfigError(f"a prepared C build is the c backend's, not the {backend} backend's", value=backend)
    if output_hold is not None and backend != "fmu":
        raise ConfigError(f"--output-hold is the fmu backend's FMU parameter, not the {backend} backend's",
                          value=output_hold)


def _summary(log: RunLog, setup: TaskSetup, config: Config, *, backend: str, hold: int, fmi: int) -> dict:
    """results.json's figures of a run of `config` (the one asked for; another rate's model is
    setup.config): the metrics (on the true state), what ran, and the backend's own entries."""
    summary = run_metrics(log, setup.task)
    summary.update(steps=setup.steps, rate_hz=1.0 / setup.h, backend=backend, scheme=setup.scheme,
                   task=setup.task.name, config=config.name, plant=setup.plant.name,
                   final_fault=int(log.col("fault")[-1]))
    if setup.task.solver == "tracking":   # on the true state: the log holds it, whatever the law was told
        summary.update(max_err_allowed=config.run_max_err,
                       path_followed=bool(summary["max_track_err"] <= config.run_max_err))
    if "c_timing" in log.meta:
        summary["c_timing"] = log.meta["c_timing"]
    if hold != 1:
        summary.update(hold_periods=hold)
    if backend == "fmu":
        summary.update(comm_step_s=log.meta["comm_step_s"], fmi=fmi, output_hold=log.meta["output_hold"])
    for key in ("fmu", "stopped", "ssp"):
        if key in log.meta:
            summary[key] = log.meta[key]
    return summary


def _write_run(folder: Path, log: RunLog, summary: dict, setup: TaskSetup, config: Config, *, csv: bool,
               plots: bool, progress: bool) -> None:
    """The run's log (log.npz, or log.csv with `csv`), results.json and figures into `folder`; a
    MuJoCo plant's run also as animation.gif (its path recorded in `summary`)."""
    log_path = folder / ("log.csv" if csv else "log.npz")
    for stale in (folder / "log.csv", folder / "log.npz"):   # a rerun in the other format replaces the old log
        if stale != log_path:
            stale.unlink(missing_ok=True)
    (log.write_csv if csv else log.write)(log_path)
    write_json(folder / "results.json", summary)
    if not plots:
        return
    from pcvcc.runs.plots import write_figures

    write_figures(log, setup, folder)
    if setup.plant.kind == MUJOCO:
        from pcvcc.physics.render import render_animation

        if progress:
            print(f"pcvcc: drawing {folder / 'animation.gif'} (MuJoCo offscreen, about 10 s)", file=sys.stderr)
        drawn, message = render_animation(config.source, setup.plant.name, log_path, folder / "animation.gif")
        print(f"pcvcc: {message}", file=sys.stderr)
        summary["animation"] = str(folder / "animation.gif") if drawn else None
        write_json(folder / "results.json", summary)
