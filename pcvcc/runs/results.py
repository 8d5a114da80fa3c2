"""The results table of docs/results.md: every task and the min-norm baseline, the paper's Table 2 beside
the task it was measured on, then the config's own tasks (paths from waypoints or a file)."""

from __future__ import annotations

import sys
from pathlib import Path

from pcvcc.config.schema import Config
from pcvcc.config.starts import solved_tasks
from pcvcc.tasks.paths import OWN_PATH_KINDS
from pcvcc.runs.metrics import NO_PATH, PAPER_PCVCC, PAPER_VOA, TABLE2_HEADERS, TABLE2_KEYS, faults_text
from pcvcc.runs.session import run_task

# (task, scheme) rows of the table, in the paper's order
ROWS = (("ok-straight", "pcvcc"), ("ok-straight", "min-norm"), ("ok-spin", "pcvcc"),
        ("adjust", "pcvcc"), ("adjust-rho0", "pcvcc"), ("hexagon", "pcvcc"))
EXTRA = (("final_track_err", "|r_p-r|(T) [m]"), ("max_abs_omega", "max|omega| [rad/s]"),
         ("max_sp_travel", "max s_p travel [m]"))


def results_markdown(config: Config, **kwargs) -> str:
    """results_table's markdown alone."""
    return results_table(config, **kwargs)[0]


def results_table(config: Config, *, backend: str = "python", out_dir: Path = Path("results"),
                  rate_hz: float | None = None, say=None) -> tuple[str, dict[str, str]]:
    """Run every row and return the markdown table: each row labelled with its plant and
    backend, the paper's Table 2 rows right after the rows of the tasks they were measured on
    (the "OK" on the kinematic plant), "(no path)" for a task without one, and the faults.
    `say` (default: stderr) gets one "k of n" line per row as it starts. A task whose start its
    arms cannot take is not run: its row says so, `say` gets why, and it is in the second result
    (task -> why), so that the others still run and the caller can say the table is not whole."""
    say = say or (lambda text: print(text, file=sys.stderr, flush=True))
    refused = solved_tasks(config)[1]
    head = [h.replace("|", "\\|") for h in ["run", *TABLE2_HEADERS, *(h for _, h in EXTRA), "faults"]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = [(task, scheme) for task, scheme in ROWS if task in config.tasks]
    # then the config's own tasks (waypoints, a recorded file), by pcvcc
    rows += [(name, "pcvcc") for name, task in config.tasks.items() if task.path.kind in OWN_PATH_KINDS]
    paper_shown = False
    for k, (task, scheme) in enumerate(rows, 1):
        say(f"pcvcc results: {k} of {len(rows)}: {task} ({scheme}, {backend} backend)")
        if task in refused:
            say(f"pcvcc results: {refused[task]}")
            lines.append("| " + " | ".join([f"`{task}` {scheme}: cannot start (see its line)"]
                                           + [""] * (len(head) - 2) + ["refused"]) + " |")
            continue
        res = run_task(config, task, backend=backend, scheme=scheme, rate_hz=rate_hz, out_dir=out_dir)
        sm = res.summary
        cell = lambda key: f"{sm[key]:.2e}" if res.tracking or "track" not in key else NO_PATH  # noqa: E731
        cells = ([f"`{task}` {scheme}, {sm['plant']} plant, {backend}"] + [cell(key) for key in TABLE2_KEYS]
                 + [cell(key) for key, _ in EXTRA] + [faults_text(sm)])
        lines.append("| " + " | ".join(cells) + " |")
        next_task = rows[k][0] if k < len(rows) else None
        if res.paper and not paper_shown and next_task != task:   # after the task's last row
            for label, figs in (("paper: PCVCC, Table 2 (its \"OK\")", PAPER_PCVCC),
                                ("paper: VOA [5], Table 2 (its \"OK\")", PAPER_VOA)):
                lines.append("| " + " | ".join([label] + [f"{figs[key]:.2e}" for key in TABLE2_KEYS]
                                               + [""] * (len(EXTRA) + 1)) + " |")
            paper_shown = True
    return "\n".join(lines), refused
