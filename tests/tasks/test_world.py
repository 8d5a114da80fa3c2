"""The plant a run is against (pcvcc.tasks.world): its servos lag and saturate as first-order
systems, its encoders quantise, its delay line delivers old readings with their own counter, its
odometry cannot see slip, and its noise generator is the specified one."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pcvcc.config.schema import Dropout, PlantSpec
from pcvcc.tasks import world as W
from pcvcc.tasks.noise import EVENTS, JITTER, NOISE, Normal, Random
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
    for k, (q_meas, seq, age) in enumerate(got):
        taken = max(0, k - 2)                       # the first reading until the line is full
        assert seq == taken + 1 and age == -1       # the plant does not tell the age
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


def test_whole_numbers_are_uniform_in_their_range_and_the_streams_of_a_seed_differ():
    draws = np.array([Random(5, EVENTS).integer(3, 10)] + [0])
    stream = Random(5, EVENTS)
    xs = np.array([stream.integer(3, 10) for _ in range(16000)])
    assert xs.min() == 3 and xs.max() == 10 and xs[0] == draws[0]
    counts = np.bincount(xs)[3:]
    assert np.all(np.abs(counts - 2000) < 200), counts   # 8 values, 2000 each, +-4.5 sigma
    firsts = {stream_id: Random(5, stream_id).uniform() for stream_id in (NOISE, EVENTS, JITTER)}
    assert len(set(firsts.values())) == 3
    assert Random(5, NOISE).normal() == Normal(5)()      # the noise stream is the one it was


def _readings(config, plant, periods):
    """(truth, readings) of `periods` periods of `plant`, every servo at 0.3 rad/s."""
    world = W.World(config, plant, _q0(config))
    u = np.full(config.n_omega, 0.3)
    truth, got = [], []
    for _ in range(periods):
        truth.append(world.q.copy())
        got.append(world.read())
        world.advance(u, config.period)
    return truth, got


def test_a_reading_of_varying_age_is_the_true_q_that_many_periods_ago_and_the_step_is_told_it(config):
    truth, got = _readings(config, PlantSpec(name="t", age_periods=(1, 2), age_known=True), 400)
    ages, seqs = [], []
    for k, (q_meas, seq, age) in enumerate(got[2:], start=2):
        assert age in (1, 2) and seq == k + 1 - age
        np.testing.assert_array_equal(q_meas, truth[k - int(age)])
        ages.append(age)
        seqs.append(seq)
    assert 0.4 < np.mean(np.array(ages) == 1) < 0.6
    assert np.all(np.diff(seqs) >= 0)   # a reading older than the last one delivered is never sent
    # untold, the same readings come with age -1
    _, untold = _readings(config, PlantSpec(name="t", age_periods=(1, 2)), 400)
    assert [g[1] for g in untold] == [g[1] for g in got] and {g[2] for g in untold} == {-1.0}


def test_a_dropout_repeats_the_old_reading_for_a_to_b_periods_about_every_n(config):
    drop = Dropout(every=33, periods=(3, 10))
    truth, got = _readings(config, PlantSpec(name="t", dropout=drop), 6600)
    seqs = np.array([g[1] for g in got])
    fresh = np.r_[True, np.diff(seqs) > 0]
    for k in np.flatnonzero(fresh):                          # outside a dropout: the reading of now
        assert seqs[k] == k + 1
        np.testing.assert_array_equal(got[k][0], truth[k])
    for k in np.flatnonzero(~fresh):
        np.testing.assert_array_equal(got[k][0], got[k - 1][0])   # the old reading, again
    # the runs of missing readings: their lengths and the spacing of their starts
    edges = np.diff(np.r_[0, (~fresh).astype(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    lengths = (ends - starts)[ends < len(seqs)]   # (the last may be cut short by the end of the record)
    assert lengths.min() >= 3 and lengths.max() <= 10 and set(lengths) == set(range(3, 11))
    gaps = np.diff(starts)
    spread = math.sqrt((45 ** 2 - 1) / 12)   # of one gap, uniform in 11..55 (mean 33)
    assert gaps.min() >= 11 and gaps.max() <= 55 and abs(gaps.mean() - 33) < 4 * spread / math.sqrt(len(gaps))


def test_a_jittered_period_lasts_within_its_share_of_h_and_the_lag_decays_over_its_true_length(config):
    tau, h, f = 0.005, config.period, 0.1
    plant = PlantSpec(name="t", lag_s=(tau,) * config.n_omega, period_jitter=f)
    world = W.World(config, plant, _q0(config))
    u = np.full(config.n_omega, 0.3)
    times = [0.0]
    for _ in range(2000):
        v0 = world.v.copy()
        world.advance(u, h)
        h_k = world.t - times[-1]
        times.append(world.t)
        np.testing.assert_allclose(world.v, u + (v0 - u) * math.exp(-h_k / tau), rtol=1e-12)
    durations = np.diff(times)
    assert np.all(np.abs(durations / h - 1) <= f) and durations.std() > 0.5 * f * h / math.sqrt(3)
    # and without jitter the time is k h exactly
    still = W.World(config, PlantSpec(name="t"), _q0(config))
    still.advance(u, h, 7)
    assert still.t == 7 * h


def test_an_acceleration_limited_servo_ramps_to_its_command(config):
    h, accel = config.period, 50.0
    plant = PlantSpec(name="t", accel_limit=(accel,) * config.n_omega)
    w = W.world_layout(config.m).unpack(W.world_parameters(config, plant))
    q, v = _q0(config), np.zeros(config.n_omega)
    u = np.linspace(-1.0, 1.0, config.n_omega)
    for k in range(1, 30):
        q_next, v_next = W.servo_step(q, v, u, w, h, config.platform)
        expected = np.clip(u, -accel * h * k, accel * h * k)   # from rest, at accel until it reaches u
        np.testing.assert_allclose(v_next, expected, rtol=0, atol=1e-15)
        # a joint still ramping over the whole period turns by the ramp's mean (RK4 on the
        # half-substep samples is exact for a velocity linear in t)
        ramping = (np.abs(u) >= accel * h * k)[2:]
        np.testing.assert_allclose((q_next[5:] - q[5:])[ramping], ((v + v_next) / 2 * h)[2:][ramping], rtol=0,
                                   atol=1e-15)
        q, v = q_next, v_next
    assert np.any(np.abs(u) > accel * h * 10)   # some channels were still ramping after 10 periods
