"""The README's results table: every task and the min-norm baseline next to the paper's Table 2."""

from __future__ import annotations

from pathlib import Path

from pcvcc.config.schema import Config
from pcvcc.runs.metrics import PAPER_PCVCC, PAPER_VOA, TABLE2_HEADERS, TABLE2_KEYS
from pcvcc.runs.session import run_task

# (task, scheme) rows of the table, in the paper's order
ROWS = (("ok-straight", "pcvcc"), ("ok-straight", "min-norm"), ("ok-spin", "pcvcc"),
        ("adjust", "pcvcc"), ("adjust-rho0", "pcvcc"), ("hexagon", "pcvcc"))
EXTRA = (("final_track_err", "|r_p-r|(T) [m]"), ("max_abs_omega", "max|omega| [rad/s]"),
         ("max_sp_travel", "max s_p travel [m]"))


def results_markdown(config: Config, *, backend: str = "python", out_dir: Path = Path("results"),
                     rate_hz: float | None = None) -> str:
    """Run every row and return the markdown table (paper rows first)."""
    head = [h.replace("|", "\\|") for h in ["run", *TABLE2_HEADERS, *(h for _, h in EXTRA)]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, figs in (("paper: PCVCC, Table 2", PAPER_PCVCC), ("paper: VOA [5], Table 2", PAPER_VOA)):
        lines.append("| " + " | ".join([label] + [f"{figs[k]:.2e}" for k in TABLE2_KEYS] + [""] * len(EXTRA)) + " |")
    for task, scheme in ROWS:
        if task not in config.tasks:
            continue
        res = run_task(config, task, backend=backend, scheme=scheme, rate_hz=rate_hz, out_dir=out_dir)
        sm = res.summary
        tracking = config.task(task).solver == "tracking"
        cell = lambda k: f"{sm[k]:.2e}" if tracking or "track" not in k else "(no path)"  # noqa: E731
        cells = [f"`{task}` {scheme}"] + [cell(k) for k in TABLE2_KEYS] + [cell(k) for k, _ in EXTRA]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
