"""The typed config: both shipped parameter sets load, and every bad value gets one clear error."""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path

import pytest

import numpy as np

from pcvcc.config import load_config
from pcvcc.config.fields import FieldReader, keys, read_fields
from pcvcc.config.schema import (Campaign, Config, ControllerSettings, Dropout, Gains, Initial, Monitors, MujocoSpec,
                                 PathSpec, PlantSpec, Platform, Target, Task, spec)
from pcvcc.config.starts import solved_task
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


def test_the_default_config_ships_the_plants_and_the_papers_law(config):
    assert list(config.plants)[0] == "ideal"
    for name in ("delay1", "delay2", "lag5", "delay1-lag5", "encoders", "base-noise", "delay1-lag5-noise",
                 "delay2-as-1", "delay2-uncompensated", "slip-odometry", "age1-2-known", "age1-2-unknown", "dropout",
                 "jitter", "accel-limit"):
        assert name in config.plants, name
    ctl = config.controller
    assert ctl.delay_periods == 0 and not any(ctl.lag_s) and ctl.gain_joints is None   # auto: the paper's law
    assert config.plant("delay1").controller.delay_periods == 1
    assert config.plant("delay2-uncompensated").controller == config.controller   # told nothing
    known = config.plant("age1-2-known")
    assert known.ages == (1, 2) and known.age_known and not config.plant("age1-2-unknown").age_known
    assert config.plant("delay2").ages == (2, 2) and config.plant("dropout").dropout.periods == (3, 10)
    assert config.plant("jitter").period_jitter == 0.1 and config.plant("accel-limit").accel_limit == (2.0,) * 14


@pytest.mark.parametrize("text,match", [
    ('[plants.x]\nwobble = 1\n', r"plants\.x\.wobble: unknown key"),
    ('[plants.x]\nslip = 1.0\n', r"plants\.x\.slip: must be < 1"),
    ('[plants.x]\nbase_pose = "gps"\n', r"plants\.x\.base_pose: got 'gps' \(allowed: true, odometry\)"),
    ('[plants.x]\npose_noise = [1e-4, 1e-4]\n', r"plants\.x\.pose_noise: needs 3 entries"),
    ('[plants.x]\nlag_s = [0.005, 0.005]\n', r"plants\.x\.lag_s: has 2 entries, needs 1 or 2 \+ 2m = 14"),
    ('[plants.x]\ncontroller = { delay_periods = 3 }\n', r"plants\.x\.controller\.delay_periods: is 3, but the step is "
                                                        r"generated for at most controller\.max_delay_periods = 2"),
    ('[plants.x]\nage_periods = [2, 1]\n', r"plants\.x\.age_periods: needs \[a, b\], whole numbers of periods "
                                           r"0 <= a <= b, got \[2\.0, 1\.0\]"),
    ('[plants.x]\nage_periods = [0.5, 1]\n', r"plants\.x\.age_periods: needs \[a, b\]"),
    ('[plants.x]\nage_periods = [1, 2]\ndelay_periods = 1\n', r"plants\.x\.age_periods: and delay_periods both say"),
    ('[plants.x]\nage_periods = [1, 3]\nage_known = true\n', r"plants\.x\.age_known: tells the step ages of up to 3 "
                                                           r"periods, but it is generated for at most"),
    ('[plants.x]\nage_known = "yes"\n', r"plants\.x\.age_known: must be true or false"),
    ('[plants.x]\ndropout = { every = 10, periods = [3, 10] }\n', r"plants\.x\.dropout\.every: is 10, but a dropout "
                                                               r"lasts up to 10 periods: every must be at least 11"),
    ('[plants.x]\ndropout = { every = 33, periods = [0, 3] }\n', r"plants\.x\.dropout\.periods: needs \[a, b\]"),
    ('[plants.x]\ndropout = { every = 33, period = [1, 3] }\n', r"plants\.x\.dropout\.period: unknown key"),
    ('[plants.x]\nperiod_jitter = 1.0\n', r"plants\.x\.period_jitter: must be < 1"),
    ('[plants.x]\nperiod_jitter = -0.1\n', r"plants\.x\.period_jitter: must be >= 0"),
    ('[plants.x]\naccel_limit = -1.0\n', r"plants\.x\.accel_limit: must be >= 0"),
    ('[plants.x]\nkind = "mujoco"\nperiod_jitter = 0.1\n', r"plants\.x\.period_jitter: is the kinematic world's"),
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


# --- bring your own arm: hand targets, limits, sizes that follow m, errors that name their file


def _arm_config(tmp_path: Path, robots: Path, text: str, arm: str = "panda") -> Path:
    urdf, frame = {"panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
                   "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector")}[arm]
    table = f'{{ urdf = "{robots / urdf}", frame = "{frame}" }}'
    return _write(tmp_path, f"arms.left = {table}\narms.right = {table}\n" + text)


def _problems(path: Path) -> list[str]:
    with pytest.raises(ConfigError) as err:
        load_config(path)
    return err.value.value


def test_hand_targets_give_the_start_angles_of_every_task_that_inherits_them(tmp_path, robots):
    cfg = load_config(_arm_config(tmp_path, robots, "[initial]\nhand_l = [0.5, 0.0, 0.3]\nhand_r = [0.4, 0.1, 0.5]\n"
                                  "[tasks.hexagon.initial]\nhand_l = [0.45, -0.5, 0.55]\n"
                                  "hand_r = [0.45, 0.5, 0.05]\n"))
    # the config holds the targets as written; each task's start is solved when it is set up
    assert cfg.task("ok-straight").initial.theta_l == () and cfg.task("ok-straight").target.theta_lp == ()
    ok, adj, hx = (solved_task(cfg, name) for name in ("ok-straight", "adjust", "hexagon"))
    assert ok.initial.hand_l == (0.5, 0.0, 0.3) and ok.initial.hand_r == (0.4, 0.1, 0.5)
    assert len(ok.initial.theta_l) == 7 and ok.initial.theta_l != ok.initial.theta_r
    assert adj.initial == ok.initial and ok.target.theta_lp == ok.initial.theta_l
    assert hx.initial.hand_l == (0.45, -0.5, 0.55) and hx.initial.theta_l != ok.initial.theta_l
    # the paper's -0.5 rad for every joint, whatever m
    assert adj.target.theta_lp == (-0.5,) * 7 and adj.target.theta_rp == (-0.5,) * 7


def test_a_file_that_gives_hand_targets_replaces_the_inherited_angles_and_back(tmp_path, robots):
    hands = _arm_config(tmp_path, robots, "[initial]\nhand_l = [0.5, 0.0, 0.3]\nhand_r = [0.5, 0.0, 0.3]\n"
                        "[tasks.hexagon.initial]\nhand_l = [0.45, -0.5, 0.55]\nhand_r = [0.45, 0.5, 0.05]\n")
    angles = tmp_path / "angles.toml"
    theta = solved_task(load_config(hands), "ok-straight").initial.theta_l
    angles.write_text(f'extends = "{hands}"\n[initial]\ntheta_l = {list(theta)}\n')
    cfg = load_config(angles)
    assert cfg.task("ok-straight").initial.theta_l == theta and cfg.task("ok-straight").initial.hand_l == ()


def test_a_config_without_its_own_name_is_named_by_its_file_stem(tmp_path):
    """Not by the file it extends (sim.toml's "sim": its build and results would overwrite the
    checkout's); a name the file gives itself stays."""
    plain = tmp_path / "my-robot.toml"
    plain.write_text('extends = "pcvcc:sim.toml"\n')
    assert load_config(plain).name == "my_robot"
    named = tmp_path / "named.toml"
    named.write_text('name = "lab"\nextends = "pcvcc:sim.toml"\n')
    child = tmp_path / "child.toml"
    child.write_text(f'extends = "{named}"\n')
    assert load_config(named).name == "lab" and load_config(child).name == "child"
    bad = tmp_path / "2nd.toml"
    bad.write_text('extends = "pcvcc:sim.toml"\n')
    assert _problems(bad) == ["name: missing, and the file name '2nd.toml' makes no C identifier fragment "
                              "(letters, digits, _): give name = \"...\""]


def test_theta_and_hand_for_one_arm_in_one_table_is_an_error(tmp_path):
    path = _write(tmp_path, "[initial]\ntheta_l = [0.0, -0.67, 0.0, 1.3, 0.0, 0.5]\nhand_l = [0.7, 0.1, 0.2]\n")
    assert _problems(path) == ["initial: gives both theta_l and hand_l; give one start per arm"]


def test_a_hand_target_needs_three_coordinates(tmp_path):
    path = _write(tmp_path, "[initial]\nhand_r = [0.7, 0.1]\n")
    assert _problems(path) == ["initial.hand_r: has 2 entries, needs 3 (x, y, z [m] in the arm's base frame)"]


def test_start_angles_outside_the_urdf_limits_are_one_error_per_field_naming_every_joint(tmp_path):
    path = _write(tmp_path, "[initial]\ntheta_l = [0.0, -4.0, 0.0, 1.3, 0.0, 3.0]\n")
    assert _problems(path) == [
        "initial.theta_l: joint 'j1' = -4 rad is outside its range [-3.8095, 2.2736]; joint 'j5' = 3 rad is "
        "outside its range [-2.9761, 2.9761] (URDF limits, rad)"]


def test_the_hexagons_sawyer_angles_give_way_to_its_hand_targets_on_another_arm(tmp_path, robots):
    # a 7-DOF arm with top-level hand targets only: sim.toml's hexagon gives 6 Sawyer angles per arm
    # and hand targets; the angles are for sim.toml's own arms, so this arm starts from the targets
    cfg = load_config(_arm_config(tmp_path, robots, "[initial]\nhand_l = [0.5, 0.0, 0.3]\nhand_r = [0.5, 0.0, 0.3]\n"))
    start = solved_task(cfg, "hexagon").initial
    assert cfg.m == 7 and len(start.theta_l) == len(start.theta_r) == 7
    assert start.hand_l == (0.45, -0.5, 0.55) and start.hand_r == (0.45, 0.5, 0.05)
    # the Sawyer itself keeps the paper's angles
    sawyer = load_config().task("hexagon").initial
    assert sawyer.theta_l == (-1.14, -1.47, -0.44, 0.95, 0.06, 0.45) and sawyer.hand_l == ()


def test_inherited_fields_of_the_wrong_size_name_the_file_they_came_from(tmp_path, robots):
    # a 7-DOF arm's config whose parent gives ok-spin a start of 6 angles per arm
    parent = tmp_path / "parent.toml"
    parent.write_text('extends = "pcvcc:sim.toml"\n[tasks.ok-spin.initial]\ntheta_l = [0.0, -0.67, 0.0, 1.3, 0.0, 0.5]\n'
                      'theta_r = [0.0, -0.67, 0.0, 1.3, 0.0, 0.5]\n')
    path = _arm_config(tmp_path, robots, "[initial]\nhand_l = [0.5, 0.0, 0.3]\nhand_r = [0.5, 0.0, 0.3]\n")
    path.write_text(path.read_text().replace('extends = "pcvcc:sim.toml"', f'extends = "{parent}"'))
    assert f'extends = "{parent}"' in path.read_text()
    assert _problems(path) == [
        f"tasks.ok-spin.initial.theta_l (from {parent}): has 6 entries, the arms have m = 7 joints",
        f"tasks.ok-spin.initial.theta_r (from {parent}): has 6 entries, the arms have m = 7 joints"]


def test_arms_of_different_m_are_one_error_and_nothing_else(tmp_path, robots):
    panda = f'{{ urdf = "{robots / "panda_description/urdf/panda.urdf"}", frame = "panda_hand_tcp" }}'
    kinova = f'{{ urdf = "{robots / "kinova_description/robots/kinova.urdf"}", frame = "j2s6s200_end_effector" }}'
    path = _write(tmp_path, f"arms.left = {panda}\narms.right = {kinova}\n")
    problems = _problems(path)
    assert len(problems) == 1 and problems[0].startswith("arms.right: has 6 joints") and "left arm has 7" in problems[0]


def test_velocity_bounds_are_the_urdfs_where_they_are_tighter(tmp_path, robots):
    cfg = load_config(_arm_config(tmp_path, robots, "[initial]\nhand_l = [0.5, 0.0, 0.3]\nhand_r = [0.5, 0.0, 0.3]\n"
                                  "[tasks.hexagon.initial]\nhand_l = [0.45, -0.5, 0.55]\n"
                                  "hand_r = [0.45, 0.5, 0.05]\n", arm="kinova"))
    joints = (0.628318530718,) * 3 + (0.837758040957,) * 3
    np.testing.assert_allclose(cfg.omega_max, (1.5, 1.5) + joints * 2, rtol=1e-12)
    np.testing.assert_allclose(cfg.omega_min, tuple(-v for v in cfg.omega_max), rtol=0)
    assert cfg.theta_min[0] == -np.inf and cfg.theta_max[3] == np.inf     # continuous joints 1 and 4


@pytest.mark.parametrize("value,expected", [
    ("-0.25", (-0.25,) * 6),
    ("{ offset = 0.1 }", tuple(v + 0.1 for v in (0.0, -0.67, 0.0, 1.3, 0.0, 0.5))),
    ("{ offset = [0.1, 0.0, 0.0, 0.0, 0.0, -0.1] }", (0.1, -0.67, 0.0, 1.3, 0.0, 0.4)),
    ("[0.0, 0.1, 0.2, 0.3, 0.4, 0.5]", (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)),
])
def test_joint_targets_as_one_number_offsets_from_the_start_or_m_numbers(tmp_path, value, expected):
    cfg = load_config(_write(tmp_path, f"[tasks.ok-straight.target]\ntheta_lp = {value}\n"))
    np.testing.assert_allclose(cfg.task("ok-straight").target.theta_lp, expected, rtol=0, atol=1e-15)


def test_arm_keys_base_lock_and_mount_are_read_and_checked(tmp_path, robots):
    urdf = robots / "panda_description/urdf/panda.urdf"
    arm = (f'{{ urdf = "{urdf}", base = "panda_link0", frame = "panda_hand_tcp", '
           f'lock = {{ panda_finger_joint1 = 0.04 }}, mount_rpy = [0.0, 0.0, 0.5] }}')
    hands = "[initial]\nhand_l = [0.5, 0.0, 0.3]\nhand_r = [0.5, 0.0, 0.3]\n" \
            "[tasks.hexagon.initial]\nhand_l = [0.45, -0.5, 0.55]\nhand_r = [0.45, 0.5, 0.05]\n"
    cfg = load_config(_write(tmp_path, f"arms.left = {arm}\narms.right = {arm}\n{hands}"))
    assert cfg.left.base == "panda_link0" and cfg.left.lock == (("panda_finger_joint1", 0.04),)
    assert cfg.left.mount_rpy == (0.0, 0.0, 0.5)
    bad = _write(tmp_path, f'arms.left = {{ urdf = "{urdf}", frame = "panda_hand_tcp", lock = 3, '
                           f'mount_rpy = [0.0, 1.0] }}\n', name="bad.toml")
    assert _problems(bad) == ["arms.left.lock: must be a table of joint = value [rad or m], got 3",
                              "arms.left.mount_rpy: has 2 entries, needs 3 (roll, pitch, yaw [rad])"]


def test_prerun_settings_and_path_scale(tmp_path):
    cfg = load_config(_write(tmp_path, "[prerun]\nrate_hz = 50.0\nmax_err = 2e-3\n"
                                       "[tasks.ok-straight.path]\nscale = 0.5\n"))
    assert (cfg.prerun_rate_hz, cfg.prerun_max_err) == (50.0, 2e-3)
    assert cfg.task("ok-straight").path.scale == 0.5 and cfg.task("ok-spin").path.scale == 1.0
    bad = _write(tmp_path, "[tasks.ok-straight.path]\nscale = 0\n", name="bad.toml")
    assert _problems(bad) == ["tasks.ok-straight.path.scale: must be > 0, got 0"]


def test_a_hand_target_reached_only_at_full_stretch_is_an_error(tmp_path, robots):
    from pcvcc.model.ik import solve_hand
    from pcvcc.model.urdf import Arm

    panda = Arm(robots / "panda_description/urdf/panda.urdf", "panda_hand_tcp")
    edge = [float(v) for v in solve_hand(panda, (1.5, 0.0, 0.3)).point]   # the nearest it comes: stretched out
    path = _arm_config(tmp_path, robots, f"[initial]\nhand_l = {edge}\nhand_r = [0.5, 0.0, 0.3]\n"
                                         "[tasks.hexagon.initial]\nhand_l = [0.45, -0.5, 0.55]\n"
                                         "hand_r = [0.45, 0.5, 0.05]\n")
    cfg = load_config(path)   # the start is solved, and refused, when a task that starts there is set up
    with pytest.raises(ConfigError) as err:
        solved_task(cfg, "ok-straight")
    head, sep, tail = str(err.value).partition(" m is reached by the left arm (panda.urdf, 'panda_link0' to "
                                               "'panda_hand_tcp') only at a singular pose")
    assert sep and head.startswith("task 'ok-straight' cannot start: initial.hand_l: [")
    assert tail.endswith("; move initial.hand_l (in the arm's base frame) within reach, away from singular poses")
    # the point is the IK's, whose last digits differ between machines: the message rounds it to
    # the micrometre (its ~1e-10 m y prints as 0), and the test compares it with that tolerance
    printed = [float(v) for v in head.partition("initial.hand_l: [")[2].removesuffix("]").split(", ")]
    assert np.allclose(printed, edge, rtol=0, atol=1e-6) and "e-" not in head and printed[1] == 0.0


def test_a_seed_is_the_preferred_posture_of_the_hand_targets_and_is_checked_once(tmp_path, robots):
    hands = ("[initial]\nhand_l = [0.5, 0.0, 0.3]\nhand_r = [0.5, 0.0, 0.3]\n{seed}"
             "[tasks.hexagon.initial]\nhand_l = [0.45, -0.5, 0.55]\nhand_r = [0.45, 0.5, 0.05]\n")
    plain = load_config(_arm_config(tmp_path, robots, hands.format(seed="")))
    seed = [0.6, 0.16, -0.6, -1.9, 0.5, 1.6, 0.4]
    seeded = load_config(_arm_config(tmp_path, robots, hands.format(seed=f"seed_l = {seed}\n")))
    a, b = solved_task(plain, "ok-straight").initial, solved_task(seeded, "ok-straight").initial
    assert a.theta_r == b.theta_r and a.theta_l != b.theta_l
    assert np.linalg.norm(np.subtract(b.theta_l, seed)) < np.linalg.norm(np.subtract(a.theta_l, seed))
    # the top-level seed serves the hexagon's own left target too, and a bad one is one error
    assert solved_task(seeded, "hexagon").initial.theta_l != solved_task(plain, "hexagon").initial.theta_l
    bad = _arm_config(tmp_path, robots, hands.format(seed="seed_l = [0.0, 0.1]\n"))
    assert _problems(bad) == ["initial.seed_l: has 2 entries, the arms have m = 7 joints"]


def test_an_unusable_arm_is_an_error_naming_its_table(tmp_path, robots):
    urdf = robots / "panda_description/urdf/panda.urdf"
    path = _write(tmp_path, f'arms.right = {{ urdf = "{urdf}", frame = "panda_hand_tcp", '
                            f'lock = {{ panda_joint4 = -1.0 }} }}\n')
    with pytest.raises(ModelError, match=r"^arms\.right: lock: joint 'panda_joint4' is on the arm's chain"):
        load_config(path)


def test_a_missing_extends_file_is_named_as_the_extends_of_its_config(tmp_path):
    child = tmp_path / "child.toml"
    child.write_text('extends = "nowhere.toml"\n')
    with pytest.raises(ConfigError) as info:
        load_config(child)
    message = str(info.value)
    assert "\n" not in message and str(tmp_path / "nowhere.toml") in message and f"the extends of {child}" in message


@dataclass(frozen=True)
class _Declared:
    n: int = field(default=2, metadata=spec("periods", "positive", "a count"))
    x: float = field(default=0.5, metadata=spec("-", "nonneg", "a share", below=(1, "a share of something")))
    v: tuple[float, ...] = field(default=(1.0, 2.0), metadata=spec("m", "positive", "a pair", size=2))
    s: str = field(default="a", metadata=spec(doc="a choice", choices=("a", "b")))
    t: float = field(default=1.0, metadata=spec("s", doc="a time", key="time"))


def test_a_declared_field_is_read_with_its_check_its_default_or_the_bases_value():
    rd = FieldReader("t.toml")
    assert read_fields(rd, {}, "tbl", _Declared) == dict(n=2, x=0.5, v=(1.0, 2.0), s="a", t=1.0)
    base = _Declared(n=5, x=0.25, v=(3.0, 4.0), s="b", t=2.0)
    assert read_fields(rd, {"n": 7, "time": 3}, "tbl", _Declared, base=base) == dict(n=7, x=0.25, v=(3.0, 4.0), s="b",
                                                                                    t=3.0)
    assert keys(_Declared) == {"n", "x", "v", "s", "time"} and not rd.problems
    read_fields(rd, {"n": 0, "x": 1.5, "v": [1, -1, 2], "s": "c", "time": "x"}, "tbl", _Declared)
    assert rd.problems == ["tbl.n: must be >= 1, got 0", "tbl.x: must be < 1 (a share of something), got 1.5",
                           "tbl.v: has 3 entries, needs 2", "tbl.v: must be > 0, got [1.0, -1.0, 2.0]",
                           "tbl.s: got 'c' (allowed: a, b)", "tbl.time: must be a finite number, got 'x'"]


# every dataclass whose fields are a config table's keys
_DECLARED = (Platform, Monitors, MujocoSpec, ControllerSettings, PlantSpec, Gains, PathSpec, Campaign, Config, Task,
             Target, Initial, Dropout)


def test_every_declared_key_says_what_it_is_and_the_user_docs_name_it():
    root = Path(__file__).resolve().parent.parent
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md")), root / "pcvcc/configs/sim.toml"]
    docs = "".join(page.read_text() for page in pages)
    declared = [(cls.__name__, f.metadata.get("key", f.name), f.metadata) for cls in _DECLARED
                for f in dataclasses.fields(cls) if f.metadata]
    assert len(declared) > 100
    assert [(c, k) for c, k, meta in declared if not meta.get("doc")] == []
    assert [(c, k) for c, k, _ in declared if not re.search(rf"\b{re.escape(k)}\b", docs)] == []


def test_a_typoed_key_suggests_the_near_one(tmp_path):
    path = tmp_path / "typo.toml"
    path.write_text('extends = "pcvcc:sim.toml"\n[platform]\nx_ll = 0.5\n')
    with pytest.raises(ConfigError, match=r"platform\.x_ll: unknown key; did you mean 'x_l'\? \(allowed: "):
        load_config(path)
    path.write_text('extends = "pcvcc:sim.toml"\n[run]\nmax_er = 0.001\n')
    with pytest.raises(ConfigError, match=r"run\.max_er: unknown key; did you mean 'max_err'\? \(allowed: "):
        load_config(path)
    path.write_text('extends = "pcvcc:sim.toml"\n[run]\nzzzz = 1\n')
    with pytest.raises(ConfigError, match=r"run\.zzzz: unknown key \(allowed: ") as err:
        load_config(path)
    assert "did you mean" not in str(err.value)
