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
    # the paper's 1.5 rad/s everywhere, but never above the URDF's limit (the Sawyer's j1: 1.328)
    arm = (1.5, 1.328, 1.5, 1.5, 1.5, 1.5)
    assert config.omega_max == (1.5, 1.5) + arm * 2
    assert config.omega_min == tuple(-v for v in config.omega_max)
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
