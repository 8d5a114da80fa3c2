"""Closed loop on the MuJoCo plant: a second of ok-straight tracks without a fault, within the
issue's figures, on the true state; adjust runs its whole 10 s to its targets with no fault (the
innovation monitor's step allowance); the C harness refuses the plant in one line; bad physics
settings are named; the run is drawn offscreen, or one line says why not."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task
from pcvcc.cli import main
from pcvcc.config import load_config
from pcvcc.controller.faults import FAULT_INNOVATION
from pcvcc.errors import ConfigError
from pcvcc.physics import render
from pcvcc.physics.mujoco_world import MujocoWorld
from pcvcc.runs.metrics import run_metrics
from pcvcc.tasks.plant import Plant

SECOND = 1000   # periods at 1 kHz


@pytest.fixture(scope="module")
def told(config, first_second):
    return run_python(first_second(config, "ok-straight", "mujoco"))


def test_a_second_of_ok_straight_on_mujoco_tracks_without_a_fault(config, told):
    figures = run_metrics(told, config.task("ok-straight"))
    assert figures["fault_bits"] == 0 and not np.any(told.col("fault"))
    assert figures["max_track_err"] <= 1e-4 and figures["chatter_rms"] <= 0.05 and figures["bound_share"] <= 0.01
    assert told.meta["plant"] == "mujoco" and len(told.data) == SECOND + 1


def test_the_robot_starts_settled_the_servos_holding_it_nothing_falls(config):
    # before t = 0 the platform settles on its contacts with the arms held; then q is put back:
    # at t = 0 the robot is at rest at its start, and with every command 0 it stays there (a
    # proportional velocity servo not holding its load let the hands sag 3.5e-4 m in 20 periods)
    q0 = setup_task(config, "ok-straight", plant="mujoco").q0
    world = MujocoWorld(config, config.plant("mujoco"), q0)
    assert np.array_equal(world.q[[0, 1, *range(3, config.nq)]], q0[[0, 1, *range(3, config.nq)]])
    assert world.q[2] == pytest.approx(q0[2], abs=1e-12) and np.abs(world.data.qvel).max() == 0.0
    hands = world.truth()[0]
    for _ in range(20):
        world.advance(np.zeros(config.n_omega), config.period)
    assert np.abs(world.truth()[0] - hands).max() < 1e-9
    assert np.abs(world.data.qvel).max() < 1e-8


def test_the_first_periods_see_no_fall_and_the_law_told_the_lags_stays_within_1e_5_m(told):
    # the start transient: the error at t = 0 (the settled platform's sink and tilt, which the
    # kinematic model does not know) does not grow in the first 20 periods (it was 2.5e-5 m at 3 ms)
    err = told.col("track_err")
    assert err[1:21].max() <= err[0] + 1e-8 and err.max() <= 1e-5


def test_the_log_is_mujocos_truth_not_the_kinematic_model_of_the_read_angles(config, told):
    # the hands are MuJoCo's sites: the platform's sink into the floor and its tilt show in them
    kinematic = np.array([Plant(config).measure(q) for q in told.data[:, 1:1 + config.nq]])
    gap = np.abs(told.block("r") - kinematic).max()
    assert 1e-8 < gap < 2e-5


def test_the_law_not_told_about_the_servos_also_tracks(config, told, first_second):
    untold = run_python(first_second(config, "ok-straight", "mujoco-untold"))
    figures = run_metrics(untold, config.task("ok-straight"))
    assert figures["fault_bits"] == 0 and figures["max_track_err"] <= 1e-4
    # told nothing, its first commands ignore the servos' lag: the start's error is larger
    start = slice(0, 20)
    assert untold.col("track_err")[start].max() > told.col("track_err")[start].max()


def test_the_c_harness_refuses_a_mujoco_plant_in_one_line(tmp_path, capsys):
    assert main(["run", "ok-straight", "--backend", "c", "--plant", "mujoco", "--no-plots", "--out",
                 str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is a mujoco plant, simulated in Python only" in err and "--backend python" in err


@pytest.mark.parametrize("table, problem", [
    ('[plants.m]\nkind = "mujoco"\nlag_s = 0.01\n', "plants.m.lag_s: is the kinematic world's"),
    ('[plants.m]\nkind = "mujoco"\nslip = 0.1\n', "plants.m.slip: is the kinematic world's"),
    ('[plants.m]\nmujoco = { timestep = 1e-4 }\n', "plants.m.mujoco: is the physics of a MuJoCo plant"),
    ('[plants.m]\nkind = "mujoco"\nmujoco = { timestep = 3e-4 }\n', "does not divide the control period"),
    ('[plants.m]\nkind = "mujoco"\nmujoco = { integrator = "leapfrog" }\n', "plants.m.mujoco.integrator: got 'leapfrog'"),
    ('[plants.m]\nkind = "mujoco"\nmujoco = { wheel_kv = -1 }\n', "plants.m.mujoco.wheel_kv: must be > 0"),
    ('[plants.m]\nkind = "mujoco"\nmujoco = { chassis_size = [1, 1] }\n', "chassis_size: has 2 entries, needs 3"),
    ('[plants.m]\nkind = "physics"\n', "plants.m.kind: got 'physics'"),
])
def test_bad_physics_settings_are_named(tmp_path, table, problem):
    path = tmp_path / "c.toml"
    path.write_text('extends = "pcvcc:sim.toml"\n' + table)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert problem in str(info.value)


def test_the_run_is_drawn_offscreen_or_one_line_says_why_not(config, told, tmp_path, monkeypatch):
    log_csv = tmp_path / "log.csv"
    told.write_csv(log_csv)
    monkeypatch.setattr(render, "BACKENDS", ("no-such-gl",))
    drawn, message = render.render_animation(config.source, "mujoco", log_csv, tmp_path / "none.gif", fps=4)
    assert not drawn and "no offscreen renderer" in message and "\n" not in message
    assert not (tmp_path / "none.gif").exists()
    monkeypatch.undo()
    drawn, message = render.render_animation(config.source, "mujoco", log_csv, tmp_path / "a.gif", fps=4)
    if not drawn:
        pytest.skip(message)
    from PIL import Image

    with Image.open(tmp_path / "a.gif") as gif:
        assert gif.n_frames == 5 and gif.size == (render.SIZE[1], render.SIZE[0])


def test_a_rate_the_physics_timestep_does_not_divide_is_refused_before_the_run(tmp_path, capsys):
    assert main(["run", "ok-straight", "--plant", "mujoco", "--rate", "4000", "--no-plots", "--out",
                 str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "does not divide the control period 0.00025 s" in err
    assert not any(tmp_path.iterdir())   # nothing half-written


def test_adjust_on_mujoco_runs_to_its_end_every_joint_on_its_target_no_fault(config):
    # its full-speed steps move the torque-limited wheels slower than the identified first-order
    # model: the innovation monitor allows servos step_lag_factor times slower on a commanded change
    # (before, it stopped the run in its second period); the whole task, 10 s of physics
    log = run_python(setup_task(config, "adjust", plant="mujoco"))
    figures = run_metrics(log, config.task("adjust"))
    assert figures["fault_bits"] == 0 and not np.any(log.col("fault"))
    tg = config.task("adjust").target
    final = log.data[-1, 1:1 + config.nq][5:]
    assert np.abs(final - np.r_[np.broadcast_to(tg.theta_lp, config.m), np.broadcast_to(tg.theta_rp, config.m)]).max() <= 1e-4


def test_without_the_step_allowance_adjust_on_mujoco_is_stopped_as_a_sensor_fault(config, first_second):
    # the allowance is what lets it run: servos allowed no slower than told (factor 1), the same
    # steps are called a sensor fault within the first 0.1 s
    strict = dataclasses.replace(config, monitors=dataclasses.replace(config.monitors, step_lag_factor=1.0))
    log = run_python(first_second(strict, "adjust", "mujoco"), steps=100)
    assert int(log.col("fault")[-1]) & FAULT_INNOVATION
