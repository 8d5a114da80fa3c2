"""The step around the law: the estimator predicts a late or held measurement, a command held k
periods is designed for k h, the monitors latch, and the robustness rule picks its gain."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pcvcc.backends.setup import setup_task
from pcvcc.controller import robust_gain
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.controller.step import FAULT_OSCILLATION, FAULT_TRACKING, controller_step
from pcvcc.tasks.plant import Plant
from pcvcc.tasks.robots import initial_configuration
from pcvcc.tasks.world import World


def _arr(x):
    return np.asarray(x).ravel()


@pytest.fixture(scope="module")
def layout(config):
    return ParamLayout.for_arms(config.m)


@pytest.fixture(scope="module")
def step(robot, layout):
    return controller_step(robot, layout, 1e-3)


def _zero_memory(config):
    return np.zeros(memory_layout(config.m, config.max_delay_periods).size)


@pytest.mark.parametrize("plant", ["delay1", "delay2", "lag5", "delay1-lag5"])
def test_the_estimate_is_the_true_configuration_when_the_law_is_told_the_plant(config, robot, plant):
    """A late measurement pushed forward by the step's own commands through its lag model: the
    step's r (of its estimate) is the true r to rounding, every period, while the path moves."""
    setup = setup_task(config, "ok-straight", plant=plant)
    world, truth = World(setup.config, setup.plant, setup.q0), Plant(setup.config)
    s, mem = np.zeros(6), setup.initial_memory()
    worst = 0.0
    for k in range(1500):
        t = k * setup.h
        q_meas, seq = world.read()
        r_p, dr_p = (_arr(v) for v in setup.path(t))
        omega, s, mem, fault, _, _, r_est, _ = (_arr(v) for v in setup.step(t, q_meas, s, r_p, dr_p, setup.params,
                                                                             seq, 1, mem))
        assert fault[0] == 0
        worst = max(worst, float(np.max(np.abs(r_est - truth.measure(world.q)))))
        world.advance(omega, setup.h)
    assert worst < 1e-10, f"estimate vs truth: {worst:.2e} m"
    assert np.max(np.abs(omega)) > 0.01   # the robot was moving


def test_a_command_held_k_periods_is_the_step_designed_for_k_h(config, robot, layout, step):
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    r_p = _arr(robot.r(q)) + np.array([2e-3, -1e-3, 1e-3, 0, 1e-3, 0])
    dr_p = np.array([0.01, 0.0, -0.01, 0.0, 0.01, 0.0])
    for k in (2, 10, 16):
        long = controller_step(robot, layout, k * 1e-3)
        held = step(0.5, q, np.zeros(6), r_p, dr_p, p, 1.0, float(k), _zero_memory(config))
        once = long(0.5, q, np.zeros(6), r_p, dr_p, p, 1.0, 1.0, _zero_memory(config))
        for name, a, b in zip(step.name_out(), held, once):
            np.testing.assert_allclose(_arr(a), _arr(b), rtol=1e-9, atol=1e-15, err_msg=f"{name}, hold {k}")


def test_tracking_lost_stops_the_robot_and_stays_latched(config, robot, layout, step):
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    r = _arr(robot.r(q))
    lost_m, periods = config.monitors.track_lost_m, round(config.monitors.track_lost_s * config.rate_hz)
    far = r + np.array([0, 0, 2 * lost_m, 0, 0, 0])   # a target the robot does not move to (q held)
    s, mem = np.zeros(6), _zero_memory(config)
    codes = []
    for k in range(periods + 5):
        omega, s, mem, fault = (_arr(v) for v in step(k * 1e-3, q, s, far, np.zeros(6), p, k + 1, 1, mem)[:4])
        codes.append(int(fault[0]))
    assert all(c & FAULT_TRACKING == 0 for c in codes[:periods - 1])
    assert codes[periods - 1] & FAULT_TRACKING and np.all(omega == 0)
    # back on the path, still stopped: a wheelchair that left its path does not carry on
    omega, s, mem, fault = (_arr(v) for v in step(1.0, q, s, r, np.zeros(6), p, 10**6, 1, mem)[:4])
    assert int(fault[0]) & FAULT_TRACKING and np.all(omega == 0)


def test_a_command_flipping_back_and_forth_is_an_oscillation_and_one_swing_is_not(config, robot, layout, step):
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    r = _arr(robot.r(q))
    kick = np.array([3e-3, 0, 0, 0, 0, 0])

    def run(targets):
        s, mem, codes = np.zeros(6), _zero_memory(config), []
        for k, target in enumerate(targets):
            omega, s, mem, fault = (_arr(v) for v in step(k * 1e-3, q, s, target, np.zeros(6), p, k + 1, 1, mem)[:4])
            codes.append(int(fault[0]))
        return codes

    # one swing out and back: the command jumps, then returns; no oscillation
    assert all(c & FAULT_OSCILLATION == 0 for c in run([r, r + kick, r, r, r, r, r, r]))
    # the target alternating every period: the commands reverse every period and the robot stops
    codes = run([r + (kick if k % 2 else -kick) for k in range(40)])
    first = next(k for k, c in enumerate(codes) if c & FAULT_OSCILLATION)
    assert first < 10 and all(c & FAULT_OSCILLATION for c in codes[first:])


def test_a_noisy_start_is_averaged_before_the_robot_moves(config):
    """With gain G the step holds still until the running mean of the readings reaches G."""
    setup = setup_task(config, "ok-straight", plant="base-noise")
    gain = setup.plant.controller.gain_pose
    world = World(setup.config, setup.plant, setup.q0)
    s, mem = np.zeros(6), setup.initial_memory()
    moved = []
    for k in range(int(1 / gain) + 3):
        q_meas, seq = world.read()
        r_p, dr_p = (_arr(v) for v in setup.path(k * setup.h))
        omega, s, mem, fault = (_arr(v) for v in setup.step(k * setup.h, q_meas, s, r_p, dr_p, setup.params, seq, 1,
                                                             mem)[:4])
        assert fault[0] == 0
        moved.append(bool(np.any(omega != 0)))
        world.advance(omega, setup.h)
    assert not any(moved[:int(1 / gain) - 1]) and all(moved[int(1 / gain):])


def test_the_rule_keeps_the_papers_law_when_told_nothing_and_guards_a_told_delay():
    h = 1e-3
    assert robust_gain.robust_gain(0, 0.0, h) == 1.0
    # the unguarded case the rule exists for: told one period, the plant two, G = 1 is unstable
    assert robust_gain.spectral_radius(0.99, 1.0, 1, 2) > 1.0
    for delay, lag in ((1, 0.0), (2, 0.0), (1, 0.005), (0, 0.02)):
        gain = robust_gain.robust_gain(delay, lag, h)
        radii = {g: robust_gain.worst_radius(g, delay, lag / h) for g in robust_gain.CANDIDATES}
        assert radii[gain] < 1.0                                        # every guarded loop decays
        assert radii[gain] <= min(radii.values()) + robust_gain.SLACK  # minimax ...
        assert all(radii[g] > min(radii.values()) + robust_gain.SLACK for g in radii if g > gain)  # ... largest


def test_auto_gains_follow_the_rule_and_explicit_ones_are_kept(config, layout):
    task = config.task("ok-straight")
    told = dataclasses.replace(config.controller, delay_periods=1)
    p = task_parameters(config, task, settings=told)
    assert p[layout.field("gain_joints").offset] == robust_gain.robust_gain(1, 0.0, config.period)
    assert p[layout.field("ctl_delay").offset] == 1.0
    p = task_parameters(config, task, settings=dataclasses.replace(told, gain_joints=0.25))
    assert p[layout.field("gain_joints").offset] == 0.25
    # the paper's law: nothing told, every gain 1, no lag
    p = task_parameters(config, task)
    assert all(p[layout.field(k).offset] == 1.0 for k in ("gain_pose", "gain_wheels", "gain_joints"))
    assert not np.any(p[layout.field("lag_weight").offset:][:config.n_omega])
