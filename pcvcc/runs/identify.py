"""`pcvcc identify`: a MuJoCo plant's servos by step response (pcvcc.physics.servo_fit), the fit as
a table and a figure, and the time constants written as what the law is told.

The lags go into the config file itself, as the plant's `[plants.NAME.controller]` table's
`lag_s` line (the table is added when the file has none; its other keys are kept), so that the
config stays the one parameter source; `--check` only compares. The file is written whole or not
at all, and read back through load_config before it replaces the old one.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np

from pcvcc.config import load_config
from pcvcc.config.schema import MUJOCO, Config
from pcvcc.config.source import resolve_path
from pcvcc.config.starts import solved_task
from pcvcc.errors import ConfigError
from pcvcc.files import atomic_path, write_json
from pcvcc.physics.servo_fit import Identification, identify_servos
from pcvcc.tasks.robots import initial_configuration

TASK = "ok-straight"
_MARK = "# written by `pcvcc identify` (step responses of the servos; docs/physics.md, \"Knowing the servos\")"
_MARKED = "# written by `pcvcc identify`"   # the mark of any version (an older one cited the README)


def lag_text(wheels: float, joints: float) -> str:
    """The lag_s line's value: 4 significant digits [s]."""
    return f"{{ wheels = {wheels:.4g}, joints = {joints:.4g} }}"


def told_text(lag_s: tuple[float, ...]) -> str:
    """A plant's told lags in lag_text's form, or the list when they are not of that form."""
    wheels, joints = lag_s[:2], lag_s[2:]
    if len(set(wheels)) == 1 and len(set(joints)) == 1:
        return lag_text(wheels[0], joints[0])
    return "[" + ", ".join(f"{v:.4g}" for v in lag_s) + "]"


def with_lag(text: str, plant: str, wheels: float, joints: float) -> str:
    """The config text with `[plants.<plant>.controller]`'s lag_s set to { wheels, joints }."""
    header = f"[plants.{plant}.controller]"
    line = f"lag_s = {lag_text(wheels, joints)}"
    lines = text.splitlines()
    starts = [i for i, ln in enumerate(lines) if ln.strip() == header]
    if not starts:
        return text.rstrip("\n") + f"\n\n{header}\n{_MARK}\n{line}\n"
    start = starts[0]
    end = next((i for i in range(start + 1, len(lines)) if lines[i].lstrip().startswith("[")), len(lines))
    body = [ln for ln in lines[start + 1:end]
            if not ln.strip().startswith(_MARKED) and not re.match(r"\s*lag_s\s*=", ln)]
    while body and not body[-1].strip():
        body.pop()
    out = lines[:start + 1] + [_MARK, line] + body + ([""] if end < len(lines) else []) + lines[end:]
    return "\n".join(out) + "\n"


def table(ident: Identification) -> str:
    """The fit, one line per step."""
    lines = [f"servo step responses of plant {ident.plant!r} at the start of {ident.task!r}: "
             "v(t) = v_end + (v_start - v_end) exp(-t / tau)",
             f"{'channel':14s} {'step [rad/s]':>12s} {'tau [ms]':>9s} {'v_start [rad/s]':>15s} "
             f"{'v_end [rad/s]':>13s} {'droop [rad/s]':>13s} {'fit rms [rad/s]':>15s}"]
    for f in ident.fits:
        lines.append(f"{f.channel:14s} {f.amplitude:12.3g} {1e3 * f.tau:9.3f} {f.v_start:15.4f} {f.v_end:13.4f} "
                     f"{f.droop:13.4f} {f.rms:15.1e}")
    lines.append("droop = step - v_end: the velocity the servo gives up to its load (the arm's weight); "
                 "v_start: the sag at a zero command")
    lines.append(f"told: lag_s = {lag_text(ident.wheels_s, ident.joints_s)} (the wheels' forward mode, the joints' "
                 "mean) [s]")
    return "\n".join(lines)


def write_figure(ident: Identification, path: Path) -> Path:
    """Each step response and its fit, one panel per channel."""
    from pcvcc.runs.plots import plt, save_png  # matplotlib only when a figure is drawn

    n = len(ident.fits)
    cols = 4
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for ax, fit in zip(axes.ravel(), ident.fits):
        t, v, v0 = ident.responses[fit.channel]
        t, v = np.r_[0.0, t], np.r_[v0, v]
        shown = t <= 8 * fit.tau   # the transient, at its own scale
        model = fit.v_end + (v0 - fit.v_end) * np.exp(-t[shown] / fit.tau)
        ax.plot(1e3 * t[shown], v[shown], lw=2.0, label="MuJoCo")
        ax.plot(1e3 * t[shown], model, "k--", lw=1.0, label=f"fit: tau {1e3 * fit.tau:.2f} ms")
        ax.axhline(fit.amplitude, color="tab:red", ls=":", lw=1.0, label="command")
        ax.set_title(f"{fit.channel}: droop {fit.droop:+.4f} rad/s", fontsize=9)
        ax.set_xlabel("t after the step [ms]")
        ax.set_ylabel("[rad/s]")
        ax.legend(fontsize=7)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    fig.suptitle(f"servo step responses, plant {ident.plant!r}, start of {ident.task!r}", fontsize=11)
    fig.tight_layout()
    return save_png(fig, path, dpi=100)


def identify(config: Config, plant: str, task: str = TASK) -> Identification:
    """Identify plant `plant`'s servos at the start of `task`.

    Raises:
        ConfigError: the plant is not a MuJoCo plant, or the task is unknown.
    """
    spec = config.plant(plant)
    if spec.kind != MUJOCO:
        mujoco_plants = [name for name, p in config.plants.items() if p.kind == MUJOCO]
        raise ConfigError(f"plant {plant!r} is a {spec.kind} plant: its servo lags are its own lag_s; "
                          "only a MuJoCo plant is identified", value=plant, allowed=mujoco_plants)
    return identify_servos(config, spec, initial_configuration(config, solved_task(config, task).initial), task)


def identify_command(config_source: str, plant: str, task: str, check: bool, write: bool, as_json: bool,
                     out: Path) -> int:
    """The body of `pcvcc identify`: 0 done (or up to date), 1 --check found other values."""
    config = load_config(config_source)
    ident = identify(config, plant, task)
    folder = Path(out) / config.name / plant
    write_json(folder / "identify.json", ident.to_json())
    figure = write_figure(ident, folder / "servos.png")
    print(json.dumps(ident.to_json(), sort_keys=True) if as_json else table(ident))
    say = lambda msg: print(f"pcvcc identify: {msg}", file=sys.stderr)  # noqa: E731
    say(f"fit figure: {figure}")
    told = told_text(config.plant(plant).controller.lag_s)
    found = lag_text(ident.wheels_s, ident.joints_s)
    if check:
        if told != found:
            say(f"plants.{plant}.controller.lag_s is {told}, the servos measure {found}: run `pcvcc identify`")
            return 1
        say(f"plants.{plant}.controller.lag_s is up to date")
        return 0
    if not write:
        return 0
    path = resolve_path(config_source, Path.cwd())
    text = with_lag(path.read_text(), plant, ident.wheels_s, ident.joints_s)
    with atomic_path(path) as tmp:
        tmp.write_text(text)
        check_cfg = load_config(str(tmp))   # never leave a config that does not load
        if told_text(check_cfg.plant(plant).controller.lag_s) != found:
            raise ConfigError(f"writing plants.{plant}.controller.lag_s into {path} did not take effect "
                              "(a later table overrides it?)", value=str(path))
    say(f"wrote plants.{plant}.controller.lag_s = {found} into {path}"
        + (" (changed: run `pcvcc generate` and commit generated/)" if told != found else " (unchanged)"))
    return 0
