"""The kinematic pre-run that `pcvcc run` does first: it passes the paper's tasks, and refuses a
path the arms cannot follow (or a joint target out of its limits) before anything runs."""

from __future__ import annotations

import pytest

from pcvcc.config import load_config
from pcvcc.runs.prerun import PathRefused, check_path, prerun
from pcvcc.runs.session import run_task


def test_every_task_of_the_default_config_passes(config):
    for name, task in config.tasks.items():
        report = prerun(config, name)
        assert report.ok, report.text()
        if task.path.kind == "none":
            assert report.steps == 0
            continue
        assert report.max_err < 1e-4 and report.min_eig > 10 * config.kkt_floor and report.min_margin > 0.5
        # a repeating path (the hour-long soak) is followed over one period
        assert report.checked == (task.path.period or task.duration)


def test_a_joint_target_outside_its_limits_is_refused_naming_the_joint(arm_configs):
    """The paper's adjust target, -0.5 rad for every joint, inherited by the Kinova."""
    cfg = load_config(arm_configs["kinova"])
    report = prerun(cfg, "adjust")
    assert not report.ok
    assert "target left 'j2s6s200_joint_2' = -0.5 rad is outside its range [0.820305, 5.46288]" in report.reasons
    assert not any("joint_1'" in r for r in report.reasons)   # continuous: any angle


def test_run_task_refuses_before_writing_anything_unless_told_not_to_check(arm_configs, tmp_path):
    cfg = load_config(arm_configs["kinova"])
    with pytest.raises(PathRefused, match="task 'adjust' refused before the run: target left 'j2s6s200_joint_2'"):
        run_task(cfg, "adjust", out_dir=tmp_path, plots=False, progress=False)
    assert not tmp_path.joinpath("kinova").exists()
    # unchecked, the step's joint-limit cut holds joint 2 at its limit instead of the target
    result = run_task(cfg, "adjust", out_dir=tmp_path, plots=False, progress=False, rate_hz=100.0, check=False)
    assert "prerun" not in result.summary
    assert result.log.block("theta_l")[:, 1].min() >= cfg.theta_min[1] - 1e-12


def test_check_path_returns_the_report_of_a_path_that_passes(config):
    report = check_path(config, "hexagon")
    assert report.ok and "hexagon: ok (pre-run of 10 s" in report.text()
