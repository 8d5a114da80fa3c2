"""The typed config: both shipped parameter sets load, and every bad value gets one clear error."""

from __future__ import annotations

from pathlib import Path

import pytest

from pcvcc.config import load_config
from pcvcc.errors import ConfigError, ModelError


def _write(tmp_path: Path, text: str, name: str = "c.toml") -> Path:
    path = tmp_path / name
    path.write_text('name = "t"\nextends = "pcvcc:sim.toml"\n' + text)
    return path


def test_default_config_is_the_papers_simulation_set(config):
    pf = config.platform
    assert (pf.a, pf.x_l, pf.y_l, pf.x_r, pf.y_r, pf.r_w) == (0.5, 0.5, 0.5, 0.5, 0.5, 0.25)
    assert config.m == 6 and config.n_omega == 14
    assert config.omega_max == (1.5,) * 14 and config.omega_min == (-1.5,) * 14
    assert {"ok-straight", "ok-spin", "adjust", "hexagon"} <= set(config.tasks)
    g = config.task("ok-straight").gains
    assert (g.zeta, g.sigma, g.alpha, g.rho, g.lambda1, g.lambda2, g.lambda3, g.b) == (1e5, 1e3, 10, 8, 2, 100, 2, -1)


def test_experiment_config_has_the_papers_coppeliasim_geometry():
    cfg = load_config("pcvcc:experiment.toml")
    pf = cfg.platform
    assert (pf.a, pf.x_l, pf.y_l, pf.x_r, pf.y_r, pf.r_w) == (0.53, 0.53, 0.53, 0.53, 0.53, 0.33)
    assert cfg.name == "experiment" and set(cfg.tasks) == set(load_config().tasks)


def test_task_targets_follow_the_paper(config):
    adj = config.task("adjust")
    assert adj.solver == "adjust" and adj.target.theta_lp == (-0.5,) * 6
    assert (adj.target.x_p, adj.target.y_p) == (1.0, 0.5)
    ok = config.task("ok-straight")
    assert ok.target.theta_lp == ok.initial.theta_l == (0.0, -0.67, 0.0, 1.3, 0.0, 0.5)
    assert config.task("ok-spin").gains.b == 1.0
    hx = config.task("hexagon")
    assert hx.initial.theta_l == (-1.14, -1.47, -0.44, 0.95, 0.06, 0.45)
    assert (hx.gains.lambda1, hx.gains.lambda2, hx.gains.lambda3) == (1.0, 10.0, 0.0)


def test_missing_urdf_is_an_error_naming_the_path(tmp_path):
    path = _write(tmp_path, '[arms.left]\nurdf = "nowhere/arm.urdf"\nframe = "hand"\n')
    with pytest.raises(ModelError, match="nowhere/arm.urdf"):
        load_config(path)


def test_frame_not_in_urdf_is_an_error_naming_the_frame(tmp_path):
    path = _write(tmp_path, '[arms.right]\nurdf = "pcvcc:sawyer6.urdf"\nframe = "gripper_tip"\n')
    with pytest.raises(ModelError, match="gripper_tip"):
        load_config(path)


def test_arm_with_a_prismatic_joint_is_an_error_naming_the_joint(tmp_path):
    urdf = (Path(__file__).resolve().parent.parent / "model/urdf/sawyer6.urdf").read_text()
    (tmp_path / "bad.urdf").write_text(urdf.replace('<joint name="j3" type="revolute">',
                                                    '<joint name="j3" type="prismatic">'))
    path = _write(tmp_path, '[arms.left]\nurdf = "bad.urdf"\nframe = "hand"\n')
    with pytest.raises(ModelError, match=r"j3.*prismatic|prismatic.*j3"):
        load_config(path)


@pytest.mark.parametrize("key,value", [("r_w", "0.0"), ("r_w", "-0.25"), ("a", "0"), ("a", "-1")])
def test_non_positive_wheel_radius_or_axle_length_is_an_error_naming_field_and_value(tmp_path, key, value):
    path = _write(tmp_path, f"[platform]\n{key} = {value}\n")
    with pytest.raises(ConfigError, match=rf"platform\.{key}: must be > 0, got {value}"):
        load_config(path)


def test_unknown_key_is_an_error_naming_it_and_the_allowed_keys(tmp_path):
    path = _write(tmp_path, "[platform]\nwheel_radius = 0.25\n")
    with pytest.raises(ConfigError, match=r"platform\.wheel_radius: unknown key \(allowed: a, r_w"):
        load_config(path)


def test_unknown_top_level_table_is_an_error(tmp_path):
    path = _write(tmp_path, "[solver]\nzeta = 1\n")
    with pytest.raises(ConfigError, match=r"solver: unknown key"):
        load_config(path)


def test_joint_vector_of_wrong_length_is_an_error_naming_m(tmp_path):
    path = _write(tmp_path, "[initial]\ntheta_l = [0.0, 0.1]\n")
    with pytest.raises(ConfigError, match=r"initial\.theta_l: has 2 entries, the arms have m = 6"):
        load_config(path)


def test_every_problem_is_reported_at_once(tmp_path):
    path = _write(tmp_path, "[platform]\nr_w = 0\na = -1\n[controller]\nrate_hz = 0\n")
    with pytest.raises(ConfigError) as err:
        load_config(path)
    text = str(err.value)
    assert "platform.r_w" in text and "platform.a" in text and "controller.rate_hz" in text


def test_non_numeric_gain_is_an_error(tmp_path):
    path = _write(tmp_path, '[gains]\nzeta = "fast"\n')
    with pytest.raises(ConfigError, match=r"gains\.zeta: must be a finite number, got 'fast'"):
        load_config(path)


def test_bad_solver_name_lists_the_allowed_ones(tmp_path):
    path = _write(tmp_path, '[tasks.ok-straight]\nsolver = "qp"\n')
    with pytest.raises(ConfigError, match=r"solver: got 'qp' \(allowed: tracking, adjust\)"):
        load_config(path)


def test_unknown_task_lists_the_valid_ones(config):
    with pytest.raises(ConfigError) as err:
        config.task("ok")
    assert str(err.value) == f"unknown task 'ok' (allowed: {', '.join(sorted(config.tasks))})"
    assert "ok-straight" in str(err.value)


def test_missing_config_file_is_an_error_naming_it(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "none.toml")


def test_invalid_toml_is_an_error_naming_the_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(ConfigError, match="broken.toml is not valid TOML"):
        load_config(path)


def test_bounds_must_straddle_zero(tmp_path):
    path = _write(tmp_path, "[bounds]\nomega_max = 1.5\nomega_min = 0.5\n")
    with pytest.raises(ConfigError, match="omega_min < 0 < omega_max"):
        load_config(path)


def test_the_default_config_ships_the_plants_and_the_papers_law(config):
    assert list(config.plants)[0] == "ideal"
    for name in ("delay1", "delay2", "lag5", "delay1-lag5", "encoders", "base-noise", "delay1-lag5-noise",
                 "delay2-as-1", "delay2-uncompensated", "slip-odometry"):
        assert name in config.plants, name
    ctl = config.controller
    assert ctl.delay_periods == 0 and not any(ctl.lag_s) and ctl.gain_joints is None   # auto: the paper's law
    assert config.plant("delay1").controller.delay_periods == 1
    assert config.plant("delay2-uncompensated").controller == config.controller   # told nothing


@pytest.mark.parametrize("text,match", [
    ('[plants.x]\nwobble = 1\n', r"plants\.x\.wobble: unknown key"),
    ('[plants.x]\nslip = 1.0\n', r"plants\.x\.slip: must be < 1"),
    ('[plants.x]\nbase_pose = "gps"\n', r"plants\.x\.base_pose: got 'gps' \(allowed: true, odometry\)"),
    ('[plants.x]\npose_noise = [1e-4, 1e-4]\n', r"plants\.x\.pose_noise: needs 3 entries"),
    ('[plants.x]\nlag_s = [0.005, 0.005]\n', r"plants\.x\.lag_s: has 2 entries, needs 1 or 2 \+ 2m = 14"),
    ('[plants.x]\ncontroller = { delay_periods = 3 }\n', r"plants\.x\.controller\.delay_periods: is 3, but the step is "
                                                        r"generated for at most controller\.max_delay_periods = 2"),
    ('[controller]\ngain_pose = 1.5\n', r"controller\.gain_pose: must be in \(0, 1\] or \"auto\""),
    ('[controller]\ndelay_periods = -1\n', r"controller\.delay_periods: must be >= 0"),
    ('[monitors]\ntrack_lost_m = 0\n', r"monitors\.track_lost_m: must be > 0"),
])
def test_a_bad_plant_controller_or_monitor_value_is_an_error_naming_the_field(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        load_config(_write(tmp_path, text))


def test_an_unknown_plant_lists_the_valid_ones(config):
    with pytest.raises(ConfigError, match=r"unknown plant 'mars'.*delay1"):
        config.plant("mars")
