"""The joint figure draws each joint's URDF limits (none for a continuous joint) and every
distinct velocity bound."""

from __future__ import annotations

import numpy as np

from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task
from pcvcc.config import load_config
from pcvcc.runs import plots


def _horizontal_levels(ax) -> set[float]:
    return {round(float(line.get_ydata()[0]), 12) for line in ax.get_lines()
            if len(set(np.asarray(line.get_ydata(), dtype=float))) == 1 and len(line.get_xdata()) == 2}


def test_joint_figure_draws_the_limits_and_the_bounds(arm_configs, tmp_path, monkeypatch):
    cfg = load_config(arm_configs["kinova"])
    setup = setup_task(cfg, "ok-straight", rate_hz=100.0)
    log = run_python(setup)
    figures = []
    monkeypatch.setattr(plots, "save_png", lambda fig, path, dpi=110: figures.append(fig))
    plots._joints(log, setup, tmp_path)
    (fig,) = figures
    vel_l, vel_r, ang_l, ang_r = fig.axes[0], fig.axes[1], fig.axes[2], fig.axes[3]
    m = cfg.m
    for side, ax in ((0, ang_l), (1, ang_r)):
        limits = {round(v, 12) for v in cfg.theta_min[side * m:(side + 1) * m] + cfg.theta_max[side * m:(side + 1) * m]
                  if np.isfinite(v)}
        assert len(limits) == 6 and limits <= _horizontal_levels(ax)   # joints 2, 3, 5: two each
    for side, ax in ((0, vel_l), (1, vel_r)):
        assert {round(v, 12) for v in cfg.omega_max[2:2 + m] + cfg.omega_min[2:2 + m]} <= _horizontal_levels(ax)
