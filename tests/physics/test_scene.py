"""The MuJoCo model built from the config: it compiles for both shipped configs (and for published
arms turned on their mounts), and at every task's start pose its hands and mounts are where
Pinocchio's kinematics put them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pcvcc.config import load_config
from pcvcc.config.starts import solved_task
from pcvcc.config.schema import MujocoSpec
from pcvcc.errors import ModelError
from pcvcc.physics.scene import build_scene
from pcvcc.physics.mujoco_world import MujocoWorld, scene_for
from pcvcc.tasks.plant import Plant
from pcvcc.tasks.robots import initial_configuration

TOL = 1e-9   # [m]


def _check_against_pinocchio(config, spec: MujocoSpec) -> None:
    scene = build_scene(config, spec)
    data = mujoco.MjData(scene.model)
    plant = Plant(config)
    for name in config.tasks:
        q = initial_configuration(config, solved_task(config, name).initial)
        q = q + np.r_[0.3, -0.2, 0.4, 0.7, -1.1, np.zeros(2 * config.m)]   # off the origin, turned, wheels turned
        scene.place(data, q)
        np.testing.assert_allclose(scene.hands(data), plant.measure(q), rtol=0, atol=TOL, err_msg=name)
        for got, want in zip(scene.mounts(data), plant.mount_points(q)):
            np.testing.assert_allclose(got, want, rtol=0, atol=TOL, err_msg=name)
        np.testing.assert_allclose(scene.configuration(data, q[2]), q, rtol=0, atol=1e-12, err_msg=name)


@pytest.mark.parametrize("source", ["pcvcc:sim.toml", "pcvcc:experiment.toml"])
def test_the_model_builds_for_each_shipped_config_and_matches_pinocchio_at_every_start_pose(source):
    config = load_config(source)
    spec = config.plant("mujoco").mujoco
    _check_against_pinocchio(config, spec)
    model = build_scene(config, spec).model
    assert model.nu == config.n_omega == 14 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.timestep * round(config.period / model.opt.timestep) == pytest.approx(config.period)
    # the wheels' contact spheres have the platform's r_w; the floor is r_w below the axle
    tyre = model.geom("tyre_l")
    assert tyre.size[0] == config.platform.r_w and model.geom("floor").pos[2] == -config.platform.r_w


@pytest.mark.parametrize("arm", ["panda", "kinova"])
def test_published_arms_turned_on_their_mounts_match_pinocchio(arm_configs, arm):
    config = load_config(arm_configs[arm])
    _check_against_pinocchio(config, config.plant("mujoco").mujoco)


def test_the_sawyer_carries_its_published_masses_and_efforts_into_the_servos(config):
    scene = build_scene(config, config.plant("mujoco").mujoco)
    model = scene.model
    arm_mass = sum(model.body_mass[model.body(f"l_{j}").id] for j in ("j0", "j1", "j2", "j3", "j4", "j5"))
    # right_l0..right_l6 of sawyer_description: 5.3213 + 4.505 + 1.745 + 2.5097 + 1.1136 + 1.5625 + 0.3292 kg
    assert arm_mass == pytest.approx(17.0863, abs=1e-6)
    efforts = model.actuator_forcerange[scene.actuators, 1]
    assert list(efforts[2:8]) == [80, 80, 40, 40, 9, 9] and list(efforts[:2]) == [80, 80]
    kv = model.actuator_gainprm[scene.actuators, 0]
    assert list(kv[2:8]) == [20.0 * e for e in (80, 80, 40, 40, 9, 9)]


def test_a_proportional_servo_not_holding_its_load_lets_the_arm_sag_at_its_droop(config):
    # placed without the settle phase's holding efforts, the arms sag: a proportional velocity
    # servo gives up load / kv of speed (the droop `pcvcc identify` measures)
    q0 = initial_configuration(config, config.task("ok-straight").initial)
    scene = scene_for(config, config.plant("mujoco"))
    data = mujoco.MjData(scene.model)
    scene.place(data, q0)
    mujoco.mj_step(scene.model, data, nstep=200 * scene.substeps)
    sag = scene.configuration(data, q0[2])[5:] - q0[5:]
    assert 0.001 < np.abs(sag).max() < 0.01


def test_a_caster_larger_than_the_wheels_is_refused(config):
    with pytest.raises(ModelError, match="caster_radius"):
        build_scene(config, MujocoSpec(caster_radius=1.0))


def test_the_world_stands_still_at_rest_on_its_wheels(config):
    q0 = initial_configuration(config, config.task("ok-straight").initial)
    world = MujocoWorld(config, config.plant("mujoco"), q0)
    for _ in range(200):
        world.advance(np.zeros(config.n_omega), config.period)
    # the platform settles into the floor by its contacts' softness only (2e-6 m) and hardly moves:
    # the sagging arms' reaction turns the wheels only through their servos' compliance
    assert abs(world.data.qpos[2]) < 1e-5 and np.abs(world.q[:3] - q0[:3]).max() < 1e-5
    # the servos hold the arms' load from the settle phase on (their holding effort): nothing sags
    assert np.abs(world.q[3:] - q0[3:]).max() < 1e-9
    hands, s_l = world.truth()
    np.testing.assert_allclose(hands, Plant(config).measure(world.q), atol=2e-5)
