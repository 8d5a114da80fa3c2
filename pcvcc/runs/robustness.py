"""`pcvcc robustness`: every plant of the config on one task, in parallel processes, as a table,
a JSON object and a figure (the true tracking error per plant; the commands where one oscillates).

Each scenario is one `pcvcc run TASK --plant NAME` (the law told that plant's controller
settings); its figures are on the true state. The C backend runs the kinematic plants (a MuJoCo
plant is simulated in Python only), the Python backend every plant. The C backend's model is generated and built once
before the workers start, so they only run the harness.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcvcc.backends.setup import setup_task
from pcvcc.config import load_config
from pcvcc.config.schema import KINEMATIC, Config
from pcvcc.controller.faults import FAULT_BITS, FAULT_OSCILLATION
from pcvcc.errors import EXIT_OFF_PATH, ConfigError
from pcvcc.files import write_json
from pcvcc.runs.expect import check_expect, failures, verdict

TASK = "ok-straight"
KEYS = ("max_track_err", "final_track_err", "max_abs_omega", "chatter_rms", "bound_share", "fault_bits",
        "fault_periods", "x_sl_err", "y_sl_err")


@dataclass
class Scenario:
    """One plant's run: its figures (KEYS), and what the figure needs."""

    name: str
    description: str
    figures: dict
    t: np.ndarray
    track_err: np.ndarray
    omega: np.ndarray
    fault: np.ndarray
    expect: tuple[str, ...] = ()

    @property
    def failed(self) -> str | None:
        """None when the row did what its plant expects (pcvcc.runs.expect), else why not."""
        f = self.figures
        return verdict(self.expect, f["fault_bits"], f["max_track_err"], f["max_err_allowed"])

    def to_json(self) -> dict:
        return dict(name=self.name, description=self.description, **{k: self.figures[k] for k in KEYS},
                    expect=list(self.expect), max_err_allowed=self.figures["max_err_allowed"], failed=self.failed)


def _run_one(args: tuple) -> Scenario:
    """One scenario, in a worker process (the config is loaded there again: Functions do not pickle)."""
    source, task, backend, plant, out_dir, built = args
    from pcvcc.runs.session import run_task

    config = load_config(source)
    result = run_task(config, task, backend=backend, plant=plant, out_dir=Path(out_dir), plots=False,
                      progress=False, built=built)
    log = result.log
    return Scenario(name=plant, description=config.plant(plant).description, figures=result.summary,
                    t=log.col("t"), track_err=log.col("track_err"), omega=log.block("omega"), fault=log.col("fault"))


def run_robustness(config: Config, *, backend: str = "python", jobs: int | None = None, task: str = TASK,
                   out_dir: Path = Path("results") / "robustness", say=None) -> list[Scenario]:
    """Run every plant of `config` on `task` with `backend`, `jobs` processes at a time."""
    say = say or (lambda msg: print(f"pcvcc robustness: {msg}", file=sys.stderr, flush=True))
    if backend not in ("python", "c"):
        raise ConfigError(f"unknown backend {backend!r} for robustness", value=backend, allowed=("python", "c"))
    config.task(task)
    for name, plant in config.plants.items():   # a word no run can judge is refused before any runs
        check_expect(f"plants.{name}.expect", plant.expect)
    built = None
    if backend == "c":   # generate and build once, before the workers fork; they only run the harness
        from pcvcc.backends.c import prepare

        say("generating and building the C harness")
        _, built = prepare(setup_task(config, task))
    jobs = max(1, jobs or os.cpu_count() or 1)
    # the C harness's world is the kinematic one: a MuJoCo plant runs in Python only
    names = [name for name, plant in config.plants.items() if backend == "python" or plant.kind == KINEMATIC]
    skipped = [name for name in config.plants if name not in names]
    if skipped:
        say(f"skipping {', '.join(skipped)}: MuJoCo plants run with the python backend only")
    say(f"{len(names)} plants on {task} with the {backend} backend, {jobs} at a time")
    work = [(config.source, task, backend, name, str(out_dir), built) for name in names]
    done: list[Scenario] = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for scenario in pool.map(_run_one, work):
            scenario.expect = config.plant(scenario.name).expect   # what the caller's config expects of it
            done.append(scenario)
            say(f"{len(done)} of {len(names)} done, {scenario.name}: max |r_p - r| {scenario.figures['max_track_err']:.2e} m, "
                f"fault bits {scenario.figures['fault_bits']}")
    return done


def table(scenarios: list[Scenario]) -> str:
    """The scenarios as a markdown table."""
    head = ["plant", "max\\|r_p-r\\| [m]", "\\|r_p-r\\|(T) [m]", "max\\|omega\\| [rad/s]", "chatter_rms [rad/s]",
            "bound_share", "fault bits", "\\|x_sl(T)-x_p\\| [m]", "\\|y_sl(T)-y_p\\| [m]", "as expected"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in scenarios:
        f = s.figures
        bits = ", ".join(f"{n} ({f['fault_periods'][n]})" for n, b in FAULT_BITS.items() if f["fault_bits"] & b) or "-"
        lines.append(f"| `{s.name}` | {f['max_track_err']:.2e} | {f['final_track_err']:.2e} | "
                     f"{f['max_abs_omega']:.3f} | {f['chatter_rms']:.4f} | {f['bound_share']:.4f} | {bits} | "
                     f"{f['x_sl_err']:.2e} | {f['y_sl_err']:.2e} | {_outcome(s)} |")
    return "\n".join(lines)


def _outcome(s: Scenario) -> str:
    """The table's last column: "yes" (with what was expected, if anything), or "**no**: why"."""
    if s.failed:
        return f"**no**: {s.failed}"
    return f"yes ({', '.join(s.expect)})" if s.expect else "yes"


def write_figure(scenarios: list[Scenario], path: Path) -> Path:
    """The true tracking error of every plant over time, and for each one that oscillated its
    commands around the moment the monitor stopped the robot, with their spectrum before it."""
    from pcvcc.runs.plots import plt, save_png  # matplotlib only when a figure is drawn

    flagged = [s for s in scenarios if np.any(s.fault.astype(int) & FAULT_OSCILLATION)]
    rows = 1 + len(flagged)
    fig, axes = plt.subplots(rows, 2 if flagged else 1, figsize=(13, 4.2 * rows), squeeze=False)
    ax = axes[0][0]
    colours = plt.get_cmap("tab20")
    for i, s in enumerate(scenarios):
        ax.semilogy(s.t, np.maximum(s.track_err, 1e-12), lw=1.0, label=s.name, color=colours(i % 20))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|r_p - r| (true) [m]")
    ax.set_title("tracking error per plant")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    if flagged:
        axes[0][1].axis("off")
    for row, s in enumerate(flagged, start=1):
        k = int(np.argmax(s.fault.astype(int) & FAULT_OSCILLATION))
        window = slice(max(0, k - 80), min(len(s.t), k + 20))
        lead = int(np.argmax(np.abs(np.diff(s.omega[:k + 1], axis=0)).max(axis=0))) if k > 1 else 0
        ax = axes[row][0]
        ax.plot(s.t[window], s.omega[window], lw=0.8)
        ax.axvline(s.t[k], color="k", ls="--", lw=0.8, label="oscillation flagged: stopped")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("omega [rad/s]")
        ax.set_title(f"{s.name}: the commands before the stop")
        ax.legend(fontsize=8)
        ax = axes[row][1]
        seg = s.omega[max(0, k - 256):k, lead]
        if len(seg) > 8:
            h = s.t[1] - s.t[0]
            spec = np.abs(np.fft.rfft(seg - seg.mean()))
            ax.semilogy(np.fft.rfftfreq(len(seg), h), np.maximum(spec, 1e-12))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|FFT omega[{lead + 1}]|")
        ax.set_title(f"{s.name}: spectrum of omega[{lead + 1}] before the stop")
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return save_png(fig, path, dpi=100)


def robustness_command(config_source: str, backend: str, jobs: int | None, as_json: bool, out: Path) -> int:
    """The body of `pcvcc robustness`: run, print, write robustness.json and robustness.png. Exit
    EXIT_OFF_PATH when a row did otherwise than its plant expects (one line on stderr naming them)."""
    config = load_config(config_source)
    scenarios = run_robustness(config, backend=backend, jobs=jobs, out_dir=out)
    obj = {"scenarios": [s.to_json() for s in scenarios]}
    write_json(out / "robustness.json", obj)
    figure = write_figure(scenarios, out / "robustness.png")
    if as_json:
        import json

        print(json.dumps(obj, sort_keys=True))
    else:
        print(table(scenarios))
        print(f"figure: {figure}")
    line = failures([(s.name, s.failed) for s in scenarios], "plants")
    if line:
        print(f"pcvcc robustness: {line}", file=sys.stderr)
        return EXIT_OFF_PATH
    return 0
