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


def _figures(monkeypatch):
    figures = {}
    monkeypatch.setattr(plots, "save_png", lambda fig, path, dpi=110: figures.__setitem__(path.name, fig))
    return figures


def test_every_figure_says_what_made_it_and_the_joints_by_their_urdf_names(config, tmp_path, monkeypatch):
    setup = setup_task(config, "ok-straight", rate_hz=100.0)
    log = run_python(setup)
    figures = _figures(monkeypatch)
    plots.write_figures(log, setup, tmp_path)
    assert set(figures) == {"paths3d.png", "errors.png", "platform.png", "joints.png"}
    for fig in figures.values():
        assert "ideal plant (kinematic), python backend, 100 Hz" in fig._suptitle.get_text()
    vel_l, _, ang_l, _ = figures["joints.png"].axes
    labels = [t.get_text() for t in ang_l.get_legend().get_texts()]
    assert labels == ["j0", "j1", "j2", "j3", "j4", "j5", "target", "URDF limits"]   # one entry per kind
    assert [t.get_text() for t in vel_l.get_legend().get_texts()][-1] == "velocity bounds"
    # the legends stand beside the plots: no bound line can hide behind one
    assert all(ax.get_legend().get_bbox_to_anchor().x0 >= ax.get_window_extent().x1 - 1
               for ax in figures["joints.png"].axes)
    norm = figures["errors.png"].axes[1]
    lo, hi = norm.get_ylim()
    assert lo > 1e-12 and lo < log.col("track_err")[1:].min() * 10   # not the t = 0 sample's 1e-16
    assert {1e-2, 1e-3, 3.25e-6} <= _horizontal_levels(norm) and hi > 1e-2   # monitor, run.max_err, paper


def test_a_task_without_a_path_draws_no_tracking_error_and_no_paper_line(config, tmp_path, monkeypatch):
    setup = setup_task(config, "adjust", rate_hz=100.0)
    log = run_python(setup)
    figures = _figures(monkeypatch)
    plots._errors(log, setup, tmp_path)
    assert all(not ax.get_lines() for ax in figures["errors.png"].axes)
    assert "(no path" in figures["errors.png"].axes[0].texts[0].get_text()


def test_a_runs_figures_take_under_half_a_megabyte(config, tmp_path):
    setup = setup_task(config, "hexagon", rate_hz=100.0)
    paths = plots.write_figures(run_python(setup), setup, tmp_path)
    assert sum(p.stat().st_size for p in paths) < 500_000


def test_the_cycle_ends_of_a_repeating_path_are_its_whole_periods():
    from pcvcc.runs.plots import cycle_ends

    class Log:   # a log of 25 s at 10 rows a second, after its first second at 1 kHz
        t = np.r_[np.arange(0, 1000) * 1e-3, np.arange(10, 251) * 0.1]

        def col(self, name):
            return self.t

    rows = cycle_ends(Log(), 10.0)
    assert list(np.round(Log.t[rows], 9)) == [10.0, 20.0]
