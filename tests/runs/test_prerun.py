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
        # the task's own step at the pre-run's 100 Hz: its sampling error (1.2e-4 m on the "OK",
        # ~h^2: 1.5e-6 m at 1 kHz), a fifth of the refusal threshold
        assert report.max_err < 0.2 * config.prerun_max_err and report.min_eig > 10 * config.kkt_floor
        assert report.min_margin > 0.5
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


def _published(tmp_path, robots, name: str, text: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nextends = "pcvcc:sim.toml"\n' + text.format(robots=robots))
    return load_config(path)


_TIAGO = """arms.left = {{ urdf = "{robots}/tiago_description/robots/tiago.urdf", base = "torso_lift_link", frame = "arm_tool_link" }}
arms.right = {{ urdf = "{robots}/tiago_description/robots/tiago.urdf", base = "torso_lift_link", frame = "arm_tool_link" }}
initial = {{ hand_l = [0.5, 0.0, 0.3], hand_r = [0.5, 0.0, 0.3] }}
tasks.hexagon.initial = {{ hand_l = [0.4, -0.4, 0.35], hand_r = [0.4, 0.6, 0.0] }}
"""
_UR10 = """arms.left = {{ urdf = "{robots}/ur_description/urdf/ur10_robot.urdf", frame = "ee_link" }}
arms.right = {{ urdf = "{robots}/ur_description/urdf/ur10_robot.urdf", frame = "ee_link" }}
initial = {{ hand_l = [0.5, 0.0, 0.3], hand_r = [0.5, 0.0, 0.3] }}
"""


def test_the_pre_run_follows_the_tasks_own_scheme(tmp_path, robots):
    """TIAGo's hexagon (issue 22): min-norm follows it (and the old minimum-norm pre-run passed
    it), but pcvcc's criterion drives arm_4_joint into its lower limit and the run ended 1 cm off
    the path with exit 0. The pre-run by the task's own step sees that and refuses it."""
    cfg = _published(tmp_path, robots, "tiago", _TIAGO)
    assert prerun(cfg, "hexagon", "min-norm").ok
    report = prerun(cfg, "hexagon", "pcvcc")
    assert not report.ok and report.max_err > cfg.prerun_max_err
    assert "joint left 'arm_4_joint' reaches its limit" in "; ".join(report.reasons)
    with pytest.raises(PathRefused, match="task 'hexagon' refused before the run: the hands cannot follow the path"):
        check_path(cfg, "hexagon", "pcvcc")


def test_a_start_that_loses_tracking_is_refused_before_the_run(tmp_path, robots):
    """A UR10 started on the hexagon at the Sawyer's angles (inherited they were, issue 22; now its
    own file must say them, else the task's hand targets start it): the run lost tracking at 4.6 s
    (0.59 m, exit 3) after the old pre-run passed; the pre-run's own step stops there and refuses."""
    sawyer = load_config().task("hexagon").initial
    angles = f"tasks.hexagon.initial = {{{{ theta_l = {list(sawyer.theta_l)}, theta_r = {list(sawyer.theta_r)} }}}}\n"
    cfg = _published(tmp_path, robots, "ur10", _UR10 + angles)
    assert cfg.task("hexagon").initial.theta_l == sawyer.theta_l
    assert prerun(_published(tmp_path, robots, "ur10", _UR10), "hexagon").ok   # from the hand targets
    report = prerun(cfg, "hexagon")
    assert not report.ok and any("step stops the robot" in r and "tracking lost" in r for r in report.reasons)


def test_a_servo_lag_the_law_cannot_stabilise_is_refused_with_exit_2(tmp_path, capsys):
    """docs/actuators.md: the feedback's margin is computed when the parameters are; a lag of 2 s
    behind a reading 1 period old leaves no feedback of the design settling within a second."""
    from pcvcc.cli import main

    cfg = tmp_path / "slow.toml"
    cfg.write_text('extends = "pcvcc:sim.toml"\n\n[plants.slow]\ndescription = "2 s servos, 1 period late"\n'
                   'lag_s = 2.0\ndelay_periods = 1\ncontroller = { lag_s = 2.0, delay_periods = 1 }\n')
    code = main(["run", "ok-straight", "--plant", "slow", "--config", str(cfg), "--out", str(tmp_path / "runs")])
    err = capsys.readouterr().err
    assert code == 2
    assert "wheels' servos cannot be stabilised: lag 2000 ms, delay 1 periods" in err and "spectral radius" in err
    assert not (tmp_path / "runs").exists()


def test_a_path_that_needs_more_than_the_told_acceleration_limit_is_refused_naming_servo_and_time(config):
    """docs/actuators.md, "Servos that saturate in acceleration": ok-straight's commands change by
    up to 1.75 rad/s^2 (left j3 at 4.63 s; 1.754 at 1 kHz), measured with the pre-run's law told no
    limit: told 1 rad/s^2 it is refused, told 2 it passes with the same figure."""
    n = config.n_omega
    passed = prerun(config, "ok-straight", accel_limit=(2.0,) * n)
    assert passed.ok and 1.7 < passed.max_accel < 1.8 and passed.accel_servo == "joint left 'j3'"
    assert abs(passed.t_max_accel - 4.63) < 0.02
    with pytest.raises(PathRefused) as refused:
        check_path(config, "ok-straight", accel_limit=(1.0,) * n)
    text = str(refused.value)
    assert "joint left 'j3' needs 1.75" in text and "at t = 4.63 s, accel_limit is 1 rad/s^2" in text
    assert "slow the path: path.scale / duration, or raise the limit" in text and "\n" not in text
    # a limit on the wheels alone (0 = none for the joints) is checked against the wheels' own need
    report = prerun(config, "ok-straight", accel_limit=(1.0, 1.0) + (0.0,) * (n - 2))
    assert report.reasons == ("left wheel needs 1.447 rad/s^2 at t = 6.13 s, accel_limit is 1 rad/s^2 (slow the "
                              "path: path.scale / duration, or raise the limit)",)


def test_a_run_whose_law_is_told_a_limit_the_path_exceeds_exits_2_before_anything_runs(tmp_path, capsys):
    from pcvcc.cli import main

    cfg = tmp_path / "accel.toml"
    cfg.write_text('extends = "pcvcc:sim.toml"\n\n[plants.accel1]\ndescription = "servos of 1 rad/s^2, told"\n'
                   'accel_limit = 1.0\ncontroller = { accel_limit = 1.0 }\n')
    code = main(["run", "ok-straight", "--plant", "accel1", "--config", str(cfg), "--out", str(tmp_path / "runs")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("pcvcc: error: task 'ok-straight' refused before the run: joint left 'j3' needs 1.75")
    assert not (tmp_path / "runs").exists()
