"""The plant a run is against (pcvcc.tasks.world): its servos lag and saturate as first-order
systems, its encoders quantise, its delay line delivers old readings with their own counter, its
odometry cannot see slip, and its noise generator is the specified one."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pcvcc.config.schema import PlantSpec
from pcvcc.tasks import world as W
from pcvcc.tasks.noise import Normal
from pcvcc.tasks.robots import initial_configuration


def _q0(config):
    return initial_configuration(config, config.task("ok-straight").initial)


def test_the_noise_generator_is_standard_normal_and_seeded():
    draws = np.array([Normal(7)() for _ in range(1)] + [0.0])
    stream = Normal(7)
    xs = np.array([stream() for _ in range(20000)])
    assert abs(xs.mean()) < 0.03 and abs(xs.std() - 1.0) < 0.03
    assert xs[0] == draws[0]                                   # the same seed, the same stream
    assert Normal(8)() != xs[0]


def test_a_lagging_servo_follows_its_first_order_law_and_saturates(config):
    tau, limit, h = 0.005, 0.8, config.period
    plant = PlantSpec(name="t", lag_s=(tau,) * config.n_omega, velocity_limit=(limit,) * config.n_omega)
    w = W.world_layout(config.m).unpack(W.world_parameters(config, plant))
    q, v0 = _q0(config), np.full(config.n_omega, 0.1)
    u = np.linspace(-1.0, 1.0, config.n_omega)
    q1, v1 = W.servo_step(q, v0, u, w, h, config.platform)
    u_sat = np.clip(u, -limit, limit)
    np.testing.assert_allclose(v1, u_sat + (v0 - u_sat) * math.exp(-h / tau), rtol=1e-13)
    # the joints turn by the servo's average over the period, u h + (v0 - u) tau (1 - e^(-h/tau)),
    # to RK4's accuracy on the exponential (4 substeps of h/4 = tau/20: about 1e-8 of the lag's part)
    exact = (u_sat * h + (v0 - u_sat) * tau * (1 - math.exp(-h / tau)))[2:]
    lag_part = np.abs(((v0 - u_sat) * tau * (1 - math.exp(-h / tau)))[2:])
    assert np.all(np.abs(q1[5:] - q[5:] - exact) <= 1e-7 * lag_part + 1e-18)


def test_encoders_quantise_and_the_delay_line_delivers_old_readings_with_their_counter(config):
    res = 2 * math.pi / 2 ** 17
    plant = PlantSpec(name="t", delay_periods=2, encoder_rad=res)
    world = W.World(config, plant, _q0(config))
    u = np.full(config.n_omega, 0.3)
    truth, got = [], []
    for _ in range(6):
        truth.append(world.q.copy())
        got.append(world.read())
        world.advance(u, config.period)
    for k, (q_meas, seq) in enumerate(got):
        taken = max(0, k - 2)                       # the first reading until the line is full
        assert seq == taken + 1
        np.testing.assert_array_equal(q_meas[3:], np.round(truth[taken][3:] / res) * res)
        np.testing.assert_array_equal(q_meas[:3], truth[taken][:3])   # the pose is exact here


def test_odometry_cannot_see_slip_but_a_localiser_can(config):
    u = np.r_[0.4, 0.3, np.zeros(config.n_omega - 2)]
    poses = {}
    for source in ("odometry", "true"):
        world = W.World(config, PlantSpec(name="t", slip=0.1, base_pose=source), _q0(config))
        for _ in range(500):
            world.read()
            world.advance(u, config.period)
        poses[source] = (world.read()[0][:3], world.q[:3])
    read, true = poses["odometry"]
    travelled = np.hypot(*(true[:2] - _q0(config)[:2]))
    assert np.hypot(*(read[:2] - true[:2])) > 0.05 * travelled   # the wheels say 10 % more than happened
    read, true = poses["true"]
    np.testing.assert_array_equal(read, true)


def test_every_shipped_plant_has_data_of_the_layout_and_the_ideal_one_is_exact(config):
    layout = W.world_layout(config.m)
    for spec in config.plants.values():
        assert W.world_parameters(config, spec).shape == (layout.size,)
    w = layout.unpack(W.world_parameters(config, config.plant("ideal")))
    assert not np.any(w["lag_half"]) and not np.any(w["noise"]) and not np.any(w["enc_res"]) and w["slip"] == 0
    # and a plant's noise draws come from its seed: two runs of one seed read the same
    noisy = dataclasses.replace(config.plant("encoders"), seed=3)
    a, b = (W.World(config, noisy, _q0(config)).read()[0] for _ in range(2))
    np.testing.assert_array_equal(a, b)
