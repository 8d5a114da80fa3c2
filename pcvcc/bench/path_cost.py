"""What a task's desired path costs per evaluation in C: callgrind's instructions inside the
generated path function (firmware_sim/bench/bench_path.c evaluates it over the task's duration).

Measured on the carry (pcvcc:carry.toml): its waypoint path (3 minimum-jerk segments, 2 of them
moving) and the same motion recorded at 100 Hz (carry.csv, a spline of 900 segments), so that
the table shows what the length of a path costs. The carry's C is generated and built into the
bench's own folder.
"""

from __future__ import annotations

import json
from pathlib import Path

from pcvcc.bench.c_step import callgrind_per_call
from pcvcc.codegen.build import build
from pcvcc.codegen.functions import c_identifier
from pcvcc.codegen.generate import generate
from pcvcc.config import load_config
from pcvcc.errors import PcvccError
from pcvcc.tools import run_tool

PATH_CONFIG = "pcvcc:carry.toml"
PATH_TASKS = ("carry", "carry-csv")
PATH_CALLS = 1000   # evaluations over the task's duration: every 9 ms of the carry's 9 s


def path_instructions(root: Path, calls: int) -> dict[str, dict]:
    """Per task of PATH_TASKS: its path function, kind, segments per hand and instructions per
    evaluation (callgrind; None without valgrind), over `calls` evaluations spread over its
    duration."""
    config = load_config(PATH_CONFIG)
    report = generate(config, root / "generated")
    built = build(report.out_dir, root / "build" / config.name, name=config.name, targets=("bench-path",))
    program = built.program("bench_path")
    out = {}
    for task in PATH_TASKS:
        function = f"{config.name}_path_{c_identifier(task)}"
        cmd = [str(program), "--task", task, "--calls", str(calls)]
        result = json.loads(run_tool(cmd, f"{program.name} failed: {' '.join(cmd)}").stdout)
        if result["path_function"] != function or result["calls"] != calls:
            raise PcvccError(f"{program.name} evaluated {result['path_function']} {result['calls']} times; "
                             f"the bench asked for {function} {calls} times")
        spec = config.task(task).path
        out[task] = dict(function=function, kind=spec.kind, interp=spec.interp,
                         segments=max(len(spec.l), len(spec.r)) - 1,
                         instructions=callgrind_per_call(cmd, function, calls))
    return out


def label(task: str, record: dict) -> str:
    """The instructions table's name of a path's row ("path carry-csv (csv, 900 segments)")."""
    return f"path {task} ({record['kind']}, {record['segments']} segments)"
