"""Bring your own arm: two published URDFs, unedited (example-robot-data), each in a config of a
few lines (urdf, base/frame, hand targets), run the paper's tasks in the C backend; a start
pose out of the limits or out of reach, and a path out of the workspace, are refused before
anything runs, with the reason and no traceback.

The arms (tests/conftest.py, ARM_CONFIGS): a 7-DOF Franka Panda whose prismatic fingers hang
after its tip frame, and a Kinova Jaco2 whose joints 1, 4 and 6 are continuous, its chain
started at its own base link and turned onto the platform by mount_rpy.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from pcvcc.backends.c import run_c
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task
from pcvcc.codegen.build import build
from pcvcc.codegen.generate import generate
from pcvcc.config import load_config
from pcvcc.config.starts import solved_task
from pcvcc.controller.faults import FAULT_TRACKING
from pcvcc.runs.metrics import run_metrics
from pcvcc.runs.model_check import hand_in_base
from pcvcc.runs.prerun import prerun
from pcvcc.runs.results import results_table

ARMS = ("panda", "kinova")   # the arm_configs fixture's
TASKS = ("ok-straight", "hexagon")


def _pcvcc(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "pcvcc", *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="session")
def arm_c(arm_configs, tmp_path_factory):
    """Each arm's config, and its C generated and built once per session."""
    root = tmp_path_factory.mktemp("arm-c")
    out = {}
    for name, path in arm_configs.items():
        config = load_config(path)
        report = generate(config, root / "generated")
        build(report.out_dir, root / "build" / config.name, name=config.name)
        out[name] = (config, root / "generated", root / "build")
    return out


def _config_with(tmp_path, arm_configs, name: str, text: str):
    path = tmp_path / f"{name}-variant.toml"
    path.write_text(f'extends = "{arm_configs[name]}"\n{text}')
    return path


@pytest.mark.parametrize("name", ARMS)
def test_each_arm_needs_a_config_of_at_most_15_lines(arm_configs, name):
    lines = [ln for ln in arm_configs[name].read_text().splitlines() if ln.strip()]
    assert len(lines) <= 15
    assert "theta" not in arm_configs[name].read_text()   # hand targets only, no joint angles


@pytest.mark.parametrize("name", ARMS)
def test_the_start_pose_puts_each_hand_on_its_target_inside_the_limits(arm_c, name):
    config = arm_c[name][0]
    lo, hi = np.array(config.theta_min), np.array(config.theta_max)
    for task in TASKS:
        initial = solved_task(config, task).initial
        for arm, theta, hand in ((config.left, initial.theta_l, initial.hand_l),
                                 (config.right, initial.theta_r, initial.hand_r)):
            np.testing.assert_allclose(hand_in_base(arm, theta), hand, rtol=0, atol=1e-9)
        theta = np.r_[initial.theta_l, initial.theta_r]
        assert np.all((lo < theta) & (theta < hi))


@pytest.mark.parametrize("name,task", [(a, t) for a in ARMS for t in TASKS])
def test_runs_in_the_c_backend_to_3um_with_no_fault(arm_c, name, task):
    config, generated_root, build_root = arm_c[name]
    assert prerun(config, task).ok
    setup = setup_task(config, task)
    log = run_c(setup, generated_root=generated_root, build_root=build_root)
    assert log.meta["backend"] == "c"
    mt = run_metrics(log, setup.task)
    assert mt["max_track_err"] <= 3e-6, mt["max_track_err"]
    assert mt["fault_bits"] == 0 and not np.any(log.col("fault"))
    assert log.data.shape[0] == setup.steps + 1


def test_the_kinova_started_at_its_own_base_link_and_turned_onto_the_platform_is_the_same_robot(
        arm_configs, robots, tmp_path):
    """A base link and a mount rotation that cancel out give the robot of the URDF's root link."""
    turned = load_config(arm_configs["kinova"])
    urdf = robots / "kinova_description/robots/kinova.urdf"
    plain = tmp_path / "plain.toml"
    plain.write_text(f'name = "plain"\nextends = "pcvcc:sim.toml"\n'
                     f'arms.left = {{ urdf = "{urdf}", frame = "j2s6s200_end_effector" }}\n'
                     f'arms.right = {{ urdf = "{urdf}", frame = "j2s6s200_end_effector" }}\n'
                     f'initial = {{ hand_l = [0.5, 0.0, 0.3], hand_r = [0.5, 0.0, 0.3] }}\n'
                     f'tasks.hexagon.initial = {{ hand_l = [0.45, -0.5, 0.55], hand_r = [0.45, 0.5, 0.05] }}\n')
    from pcvcc.tasks.robots import initial_configuration, robot_for

    a, b = robot_for(load_config(plain)), robot_for(turned)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = initial_configuration(turned, solved_task(turned, "ok-straight").initial) + rng.normal(0, 0.3, turned.nq)
        np.testing.assert_allclose(np.asarray(a.r(q)), np.asarray(b.r(q)), rtol=0, atol=1e-15)
        np.testing.assert_allclose(np.asarray(a.K(q)), np.asarray(b.K(q)), rtol=0, atol=1e-15)


def test_joint_angles_inherited_outside_the_urdf_limits_are_an_error_before_the_run(robots, tmp_path):
    """The paper's Sawyer angles, inherited by a Kinova: each joint named with its range."""
    urdf = robots / "kinova_description/robots/kinova.urdf"
    cfg = tmp_path / "kinova.toml"
    cfg.write_text(f'name = "k"\nextends = "pcvcc:sim.toml"\n'
                   f'arms.left = {{ urdf = "{urdf}", frame = "j2s6s200_end_effector" }}\n'
                   f'arms.right = {{ urdf = "{urdf}", frame = "j2s6s200_end_effector" }}\n')
    done = _pcvcc("run", "ok-straight", "--config", str(cfg), "--out", str(tmp_path / "res"))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "initial.theta_l (from pcvcc:sim.toml): joint 'j2s6s200_joint_2' = -0.67 rad is outside its range " \
           "[0.820305, 5.46288]" in done.stderr
    # the hexagon's angles are the Sawyer's: another arm starts that task from its hand targets
    assert "tasks.hexagon.initial.theta_r" not in done.stderr
    assert not (tmp_path / "res").exists()


def test_an_unreachable_hand_target_is_an_error_naming_arm_target_and_distance(arm_configs, tmp_path):
    cfg = _config_with(tmp_path, arm_configs, "panda", "initial = { hand_r = [1.5, 0.0, 0.3] }\n")
    done = _pcvcc("run", "ok-straight", "--config", str(cfg), "--out", str(tmp_path / "res"))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "initial.hand_r: [1.5, 0, 0.3] m is out of reach of the right arm (panda.urdf, 'panda_link0' to " \
           "'panda_hand_tcp') by 0.553 m" in done.stderr
    assert not (tmp_path / "res").exists()


def test_a_path_out_of_the_workspace_is_refused_before_the_run(arm_configs, tmp_path):
    """The "OK" three times its size on a vertical board from near the top of the Panda's reach."""
    cfg = _config_with(tmp_path, arm_configs, "panda",
                       "initial = { hand_l = [0.2, 0.0, 1.1], hand_r = [0.2, 0.0, 1.1] }\n"
                       "tasks.ok-straight.path = { tilt_deg = 90.0, scale = 3.0 }\n")
    done = _pcvcc("run", "ok-straight", "--backend", "c", "--config", str(cfg), "--out", str(tmp_path / "res"))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "task 'ok-straight' refused before the run: the hands cannot follow the path" in done.stderr
    assert "it passes a singular pose" in done.stderr
    assert not (tmp_path / "res").exists()
    # the same path at its own size, from a reachable start, runs
    own = load_config(_config_with(tmp_path, arm_configs, "panda", "tasks.ok-straight.path = { tilt_deg = 90.0 }\n"))
    ok = prerun(own, "ok-straight")
    # the task's own step at the pre-run's 100 Hz: its sampling error, a fifth of the threshold
    assert ok.ok and ok.max_err < 0.2 * own.prerun_max_err


def test_the_refused_path_run_anyway_ends_stopped_by_the_tracking_monitor(arm_configs, tmp_path):
    """--no-prerun: the law meets the singular pose, tracking is lost, the monitor stops the robot
    (latched) and the run exits 3 with the fault in its JSON, instead of running on silently."""
    cfg = _config_with(tmp_path, arm_configs, "panda",
                       "initial = { hand_l = [0.2, 0.0, 1.1], hand_r = [0.2, 0.0, 1.1] }\n"
                       "tasks.ok-straight.path = { tilt_deg = 90.0, scale = 3.0 }\n")
    done = _pcvcc("run", "ok-straight", "--config", str(cfg), "--no-prerun", "--no-plots", "--json",
                  "--out", str(tmp_path / "res"))
    assert done.returncode == 3, done.stderr
    summary = json.loads(done.stdout)
    assert summary["final_fault"] & FAULT_TRACKING and summary["fault_periods"]["tracking"] > 0
    assert "prerun" not in summary


def test_check_model_prints_m_joints_limits_solved_angles_and_hands(arm_configs):
    done = _pcvcc("check-model", "--config", str(arm_configs["kinova"]), "--samples", "5")
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "m = 6 joints per arm" in out
    assert "chain 'j2s6s200_link_base' -> 'j2s6s200_end_effector'" in out
    assert "j2s6s200_joint_2" in out and "0.8203" in out and "5.4629" in out
    assert "j2s6s200_joint_1" in out and "(continuous)" in out and "-inf" in out
    assert "solved for hand target [0.000, -0.500, 0.300]" in out
    assert "hand [0.0000, -0.5000, 0.3000] m" in out
    assert "hexagon: ok" in out and "FAIL" not in out


def test_runs_of_two_arms_keep_their_own_results_folders(arm_configs, tmp_path):
    for name in ARMS:
        done = _pcvcc("run", "ok-straight", "--config", str(arm_configs[name]), "--rate", "250", "--no-plots",
                      "--json", "--out", str(tmp_path))
        assert done.returncode == 0, done.stderr
        summary = json.loads(done.stdout)
        assert summary["config"] == name and summary["prerun"]["ok"]
        assert json.loads((tmp_path / name / "ok-straight-pcvcc-python" / "results.json").read_text()) == summary


@pytest.mark.parametrize("name", ARMS)
def test_the_resolved_config_is_strict_json_even_with_unbounded_joints(arm_c, name):
    config, generated_root, _ = arm_c[name]
    text = (generated_root / config.name / f"{config.name}_resolved.json").read_text()

    def refuse(constant: str):
        raise AssertionError(f"{constant} is not JSON")

    data = json.loads(text, parse_constant=refuse)
    assert ("-inf" in data["config"]["theta_min"]) == (name == "kinova")


# Published arms with only top-level hand targets (issue 22): every task they do not override
# starts where it should for them, the hexagon from sim.toml's hand targets (its angles are the
# Sawyer's). A 7-joint Panda and a 6-joint UR10 run it; TIAGo's arm from its torso, with the hand
# targets a user tried, cannot follow it and is refused before the run (never 1 cm off, exit 0).
TOP_LEVEL_ONLY = {
    "panda": """name = "panda_top"
extends = "pcvcc:sim.toml"
arms.left = {{ urdf = "{robots}/panda_description/urdf/panda.urdf", frame = "panda_hand_tcp" }}
arms.right = {{ urdf = "{robots}/panda_description/urdf/panda.urdf", frame = "panda_hand_tcp" }}
initial = {{ hand_l = [0.5, 0.0, 0.3], hand_r = [0.5, 0.0, 0.3] }}
""",
    "ur10": """name = "ur10"
extends = "pcvcc:sim.toml"
arms.left = {{ urdf = "{robots}/ur_description/urdf/ur10_robot.urdf", frame = "tool0" }}
arms.right = {{ urdf = "{robots}/ur_description/urdf/ur10_robot.urdf", frame = "tool0" }}
initial = {{ hand_l = [0.6, 0.0, 0.3], hand_r = [0.6, 0.0, 0.3] }}
""",
}
TIAGO = """name = "tiago"
extends = "pcvcc:sim.toml"
arms.left = {{ urdf = "{robots}/tiago_description/robots/tiago.urdf", base = "torso_lift_link", frame = "arm_tool_link" }}
arms.right = {{ urdf = "{robots}/tiago_description/robots/tiago.urdf", base = "torso_lift_link", frame = "arm_tool_link" }}
initial = {{ hand_l = [0.5, 0.0, 0.3], hand_r = [0.5, 0.0, 0.3] }}
tasks.hexagon.initial = {{ hand_l = [0.4, -0.4, 0.35], hand_r = [0.4, 0.6, 0.0] }}
"""


@pytest.mark.parametrize("name, task", [("panda", "ok-straight"), ("panda", "hexagon"), ("ur10", "hexagon")])
def test_an_arm_with_only_top_level_hand_targets_runs_the_tasks_it_inherits(robots, tmp_path, name, task):
    path = tmp_path / f"{name}.toml"
    path.write_text(TOP_LEVEL_ONLY[name].format(robots=robots))
    config = load_config(path)
    assert len(solved_task(config, "hexagon").initial.theta_l) == config.m
    setup = setup_task(config, task)
    figures = run_metrics(run_python(setup), setup.task)
    assert figures["fault_bits"] == 0 and figures["max_track_err"] <= 3e-6, figures


def test_a_hexagon_the_arm_cannot_follow_is_refused_before_the_run(robots, tmp_path):
    path = tmp_path / "tiago.toml"
    path.write_text(TIAGO.format(robots=robots))
    done = _pcvcc("run", "hexagon", "--config", str(path), "--backend", "c", "--no-plots", "--json",
                  "--out", str(tmp_path / "results"))
    err = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert any("task 'hexagon' refused before the run: the hands cannot follow the path" in line for line in err)
    assert not (tmp_path / "results").exists() or not any((tmp_path / "results").rglob("log.npz"))


# A UR3 (about 0.5 m of reach) with hand targets of its own at the top level only: the hexagon it
# inherits from sim.toml starts from hand targets 0.87 m and 0.67 m from each arm's base, out of
# its reach. Only the tasks that start there are refused, and only when they run, saying what to
# change; every other task runs.
UR3 = """name = "ur3"
extends = "pcvcc:sim.toml"
arms.left = {{ urdf = "{robots}/ur_description/urdf/ur3_robot.urdf", frame = "tool0" }}
arms.right = {{ urdf = "{robots}/ur_description/urdf/ur3_robot.urdf", frame = "tool0" }}
initial = {{ hand_l = [0.3, 0.0, 0.2], hand_r = [0.3, 0.0, 0.2] }}
"""


@pytest.fixture
def ur3(robots, tmp_path):
    path = tmp_path / "ur3.toml"
    path.write_text(UR3.format(robots=robots))
    return path


def test_a_ur3_whose_inherited_hexagon_start_is_out_of_reach_runs_ok_straight(ur3, tmp_path):
    done = _pcvcc("run", "ok-straight", "--config", str(ur3), "--rate", "250", "--no-plots", "--json",
                  "--out", str(tmp_path / "res"))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["final_fault"] == 0 and summary["fault_bits"] == 0 and summary["path_followed"]


def test_the_ur3_hexagon_is_refused_at_its_run_in_one_line_naming_what_to_change_which_helps(ur3, tmp_path):
    done = _pcvcc("run", "hexagon", "--config", str(ur3), "--no-plots", "--out", str(tmp_path / "res"))
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    line = lines[0]
    assert line.startswith("pcvcc: error: task 'hexagon' cannot start: tasks.hexagon.initial.hand_l (from "
                           "pcvcc:sim.toml): [0.45, -0.5, 0.55] m is out of reach of the left arm (ur3_robot.urdf, "
                           "'world' to 'tool0') by ")
    assert "tasks.hexagon.initial.hand_r (from pcvcc:sim.toml): [0.45, 0.5, 0.05] m is out of reach of the right arm" \
        in line
    assert line.endswith("the hexagon runs through both hands' starts, its radius half their distance: move the hands "
                         "(tasks.hexagon.initial.hand_l and tasks.hexagon.initial.hand_r, each in its arm's base "
                         "frame) within reach; closer together makes the hexagon smaller, and the mounts (platform.y_l, "
                         "platform.y_r) moved inward let them move inward by as much with the hexagon in place")
    assert not (tmp_path / "res").exists()
    # doing what it says: the mounts and the hands moved inward by as much, a smaller hexagon
    fixed = tmp_path / "ur3-fixed.toml"
    fixed.write_text(f'extends = "{ur3}"\nplatform = {{ y_l = 0.15, y_r = 0.15 }}\n'
                     'tasks.hexagon.initial = { hand_l = [0.3, -0.15, 0.35], hand_r = [0.3, 0.15, 0.05] }\n')
    done = _pcvcc("run", "hexagon", "--config", str(fixed), "--rate", "250", "--no-plots", "--json",
                  "--out", str(tmp_path / "res"))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["fault_bits"] == 0 and summary["max_track_err"] <= 3e-6, summary["max_track_err"]


def test_the_ur3_c_leaves_the_hexagon_out_and_runs_ok_straight_with_no_fault(ur3, tmp_path):
    """Generation solves each task's start: the hexagon, out of reach, is left out of the task
    table (the generation says why); ok-straight runs in the C harness."""
    config = load_config(ur3)
    report = generate(config, tmp_path / "generated")
    assert list(report.left_out) == ["hexagon"] and "out of reach" in report.left_out["hexagon"]
    assert "left out of the task table: task 'hexagon' cannot start" in report.text()
    tasks = json.loads((report.out_dir / "ur3_resolved.json").read_text())["tasks"]
    assert [t["name"] for t in tasks] == [name for name in config.tasks if name != "hexagon"]
    setup = setup_task(config, "ok-straight")
    log = run_c(setup, generated_root=tmp_path / "generated", build_root=tmp_path / "build")
    figures = run_metrics(log, setup.task)
    assert figures["fault_bits"] == 0 and not np.any(log.col("fault"))
    assert figures["max_track_err"] <= config.run_max_err, figures["max_track_err"]


def test_the_ur3_results_table_runs_every_task_that_can_start_and_marks_the_hexagon_refused(ur3, tmp_path):
    """`pcvcc results` does not stop at a task whose start is out of reach: its row says it
    could not start, why goes to `say`, and the caller learns the table is not whole."""
    config = load_config(ur3)
    config = dataclasses.replace(config, tasks={n: config.tasks[n] for n in ("ok-straight", "hexagon")})
    said = []
    table, refused = results_table(config, out_dir=tmp_path / "res", rate_hz=250, say=said.append)
    assert list(refused) == ["hexagon"] and "out of reach" in refused["hexagon"]
    rows = {line.split("|")[1].strip(): line for line in table.splitlines()[2:]}
    assert "`hexagon` pcvcc: cannot start (see its line)" in rows and rows[
        "`hexagon` pcvcc: cannot start (see its line)"].rstrip(" |").endswith("refused")
    straight = [line for label, line in rows.items() if label.startswith("`ok-straight` pcvcc")]
    assert len(straight) == 1 and "refused" not in straight[0] and "e-" in straight[0]
    assert any(text == f"pcvcc results: {refused['hexagon']}" for text in said)
