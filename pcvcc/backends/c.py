"""The C backend: a task run by the generated controller in the firmware harness.

generate (only files whose bytes change are rewritten) -> build (make, incremental) -> run the
harness (its binary rows taken from a pipe as they come) -> a RunLog with the Python backend's columns and row semantics.

Where the C lives: the shipped default config at its own rate is the committed generated/sim/;
any other config, or another --rate (a new model "<name>_<rate>hz", since the steps are generated
for one period), is generated into build/generated/<name>/. The build goes to build/<name>/.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from pcvcc.backends.python import Progress
from pcvcc.backends.setup import TaskSetup
from pcvcc.codegen.build import BuildResult, build
from pcvcc.codegen.contract import Resolved
from pcvcc.config.schema import KINEMATIC
from pcvcc.codegen.generate import default_generated_root, generate
from pcvcc.errors import ConfigError, PcvccError
from pcvcc.locations import checkout_root
from pcvcc.tasks.log import LogBuilder, RunLog, log_columns

_PIPE_CHUNK_ROWS = 1000   # rows read from the harness at a time: a progress update every second of a 1 kHz task


def generate_for(setup: TaskSetup, generated_root: Path | None = None) -> tuple[Path, str]:
    """Generate (if anything changed) the model that runs `setup`, and check its task table.

    Args:
        setup: the resolved task; its config and period pick the model.
        generated_root: folder of the model folders (default: see the module docstring).

    Returns:
        The model's generated folder and the model's name.
    """
    config = setup.config
    root = Path(generated_root) if generated_root is not None else default_generated_root(config)
    report = generate(config, root)
    checkout = checkout_root()
    if report.written and checkout is not None and root.resolve() == checkout / "generated":
        print(f"pcvcc: regenerated {', '.join(report.written)} in {report.out_dir} (commit them)",
              file=sys.stderr)
    check_task_data(report.out_dir / f"{config.name}_resolved.json", setup)
    return report.out_dir, config.name


def prepare(setup: TaskSetup, *, generated_root: Path | None = None,
            build_root: Path | None = None) -> tuple[Path, BuildResult]:
    """Generate (if anything changed) and build the model that runs `setup`.

    Args:
        setup: the resolved task; its config and period pick the model.
        generated_root: folder of the model folders (default: see the module docstring).
        build_root: folder of the build folders (default: build/ in the checkout).

    Returns:
        The model's generated folder and the build.
    """
    gen_dir, name = generate_for(setup, generated_root)
    build_dir = Path(build_root) / name if build_root is not None else None
    return gen_dir, build(gen_dir, build_dir, name=name)


def check_task_data(resolved_json: Path, setup: TaskSetup) -> None:
    """The harness takes q0 and p from the generated task table (p's controller settings from
    the plant table); they must be the setup's."""
    resolved = Resolved.load(resolved_json)
    task = resolved.task(setup.task.name)
    # the generated plant table holds the kinematic plants (the C world's); a MuJoCo plant's
    # controller settings reach the step as p itself (the FMU's parameters), checked below
    kinematic = setup.plant.kind == KINEMATIC
    plant = resolved.plant(setup.plant.name)
    if task is None or (kinematic and plant is None):
        raise PcvccError(f"task {setup.task.name!r} or plant {setup.plant.name!r} is not in {resolved_json}")
    params = np.array(task.params[setup.scheme])
    block = slice(resolved.controller_block.offset, resolved.controller_block.offset + resolved.controller_block.size)
    params[block] = plant.controller if kinematic else setup.params[block]
    if not (np.array_equal(task.q0, setup.q0) and np.array_equal(params, setup.params)
            and task.steps == setup.config.periods(setup.task)):  # the whole task, whatever the run's length
        raise PcvccError(f"the generated task table in {resolved_json} does not match task "
                         f"{setup.task.name!r} ({setup.scheme}): regenerate")


def run_c(setup: TaskSetup, *, progress: Progress | None = None, steps: int | None = None,
          generated_root: Path | None = None, build_root: Path | None = None,
          built: BuildResult | None = None) -> RunLog:
    """Run the task closed-loop in the C harness; same log as run_python.

    Args:
        setup: the resolved task.
        progress: called as progress(k, total) before and after the run.
        steps: run only the first `steps` periods (default: the whole task).
        generated_root: see `prepare`.
        build_root: see `prepare`.
        built: the build `prepare` made of this config's model (then nothing is generated or built
            again: a caller running many tasks or plants prepares once; the task table is still
            checked against the setup).

    Returns:
        The log; meta["c_timing"] holds the harness's controller call times [ns] and missed
        deadlines.
    """
    if setup.plant.kind != KINEMATIC:
        raise ConfigError(f"plant {setup.plant.name!r} is a {setup.plant.kind} plant, simulated in Python only; the C "
                          "harness's world is the kinematic one: run it with --backend python or fmu",
                          value=setup.plant.name)
    n_steps = setup.steps if steps is None else steps
    if built is None:
        _, result = prepare(setup, generated_root=generated_root, build_root=build_root)
    else:
        check_task_data(built.gen_dir / f"{built.name}_resolved.json", setup)
        result = built
    if progress is not None:
        progress(0, n_steps)
    config = setup.config
    rows = LogBuilder(config.m, setup.h, config.log_full_s, config.log_rate_hz)
    with tempfile.TemporaryDirectory(prefix="pcvcc-c-run-") as tmp:
        timing_path = Path(tmp) / "timing.json"
        cmd = [str(result.harness), "--task", setup.task.name, "--scheme", setup.scheme, "--plant", setup.plant.name,
               "--out", "-", "--binary", "--timing", str(timing_path)]
        if steps is not None:
            cmd += ["--steps", str(steps)]
        stderr = _stream_rows(cmd, len(log_columns(config.m)), rows,
                              None if progress is None else lambda k: progress(min(k, n_steps), n_steps))
        timing = json.loads(timing_path.read_text())
    if progress is not None:
        progress(n_steps, n_steps)
        sys.stderr.write(stderr)  # the harness's timing line, for whoever watches the run
    return rows.log(dict(task=setup.task.name, scheme=setup.scheme, rate_hz=1.0 / setup.h, backend="c",
                         plant=setup.plant.name, model=result.name, harness=str(result.harness), c_timing=timing))


def _stream_rows(cmd: list[str], n_columns: int, rows: LogBuilder, progress) -> str:
    """Run the harness, taking its binary log rows from the pipe as they come (a one-hour run's
    rows never sit in a file or in memory all at once) and calling progress(rows so far).

    Returns:
        What the harness wrote on stderr.

    Raises:
        PcvccError: it could not run or failed (with its error output).
    """
    row_bytes = n_columns * np.dtype(np.float64).itemsize
    with tempfile.TemporaryFile(mode="w+b") as err:
        try:
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err)
        except OSError as exc:
            raise PcvccError(f"the C harness failed: cannot run {cmd[0]}: {exc}", value=" ".join(cmd)) from exc
        buffer, seen = b"", 0
        with proc:
            while chunk := proc.stdout.read(_PIPE_CHUNK_ROWS * row_bytes):
                buffer += chunk
                whole = len(buffer) // row_bytes * row_bytes
                if whole:
                    rows.add(np.frombuffer(buffer[:whole], dtype=np.float64).reshape(-1, n_columns))
                    seen += whole // row_bytes
                    buffer = buffer[whole:]
                    if progress is not None:
                        progress(seen)
        err.seek(0)
        stderr = err.read().decode(errors="replace")
    if proc.returncode != 0 or buffer:
        raise PcvccError(f"the C harness failed (exit status {proc.returncode}): {' '.join(cmd)}:\n{stderr.strip()}",
                         value=" ".join(cmd))
    return stderr
