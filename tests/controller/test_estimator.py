"""The step around the law: the estimator predicts a late or held measurement, a command held k
periods is designed for k h, the monitors latch, and the robustness rule picks its gain."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pcvcc.backends.setup import setup_task
from pcvcc.controller import robust_gain
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.faults import FAULT_OSCILLATION, FAULT_TRACKING
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.controller.ports import step_call
from pcvcc.controller.step import controller_step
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
        q_meas, seq = world.read()[:2]
        r_p, dr_p, ddr_p = (_arr(v) for v in setup.path(t))
        out = step_call(setup.step, t=t, q=q_meas, seq=seq, r_p=r_p, dr_p=dr_p, ddr_p=ddr_p, p=setup.params, s=s,
                        mem=mem)
        omega, s, mem, fault, r_est = (out[n] for n in ("omega", "s_next", "mem_next", "fault", "r"))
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
        inputs = dict(t=0.5, q=q, seq=1.0, r_p=r_p, dr_p=dr_p, p=p, s=np.zeros(6), mem=_zero_memory(config))
        held = step_call(step, hold=float(k), **inputs)
        once = step_call(long, hold=1.0, **inputs)
        for name in step.name_out():
            np.testing.assert_allclose(held[name], once[name], rtol=1e-9, atol=1e-15, err_msg=f"{name}, hold {k}")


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
        out = step_call(step, t=k * 1e-3, q=q, seq=k + 1, r_p=far, dr_p=np.zeros(6), p=p, s=s, mem=mem)
        omega, s, mem, fault = (out[n] for n in ("omega", "s_next", "mem_next", "fault"))
        codes.append(int(fault[0]))
    assert all(c & FAULT_TRACKING == 0 for c in codes[:periods - 1])
    assert codes[periods - 1] & FAULT_TRACKING and np.all(omega == 0)
    # back on the path, still stopped: a wheelchair that left its path does not carry on
    out = step_call(step, t=1.0, q=q, seq=10**6, r_p=r, dr_p=np.zeros(6), p=p, s=s, mem=mem)
    assert int(out["fault"][0]) & FAULT_TRACKING and np.all(out["omega"] == 0)
    # and whatever the readings: huge, or not finite, the latch holds
    for bad in (1e308, np.inf, np.nan, -1e300):
        q_bad = q.copy()
        q_bad[6] = bad
        out = step_call(step, t=1.001, q=q_bad, seq=10**6 + 1, r_p=r, dr_p=np.zeros(6), p=p, s=s,
                        mem=out["mem_next"])
        assert int(out["fault"][0]) & FAULT_TRACKING and np.all(out["omega"] == 0), bad
        assert np.all(np.isfinite(out["mem_next"])), bad


def test_a_command_flipping_back_and_forth_is_an_oscillation_and_one_swing_is_not(config, robot, layout, step):
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    r = _arr(robot.r(q))
    kick = np.array([3e-3, 0, 0, 0, 0, 0])

    plant = Plant(config)

    def run(targets):
        """The robot moving as commanded (the readings agree with the step's model)."""
        s, mem, codes, q_k = np.zeros(6), _zero_memory(config), [], q.copy()
        for k, target in enumerate(targets):
            out = step_call(step, t=k * 1e-3, q=q_k, seq=k + 1, r_p=target, dr_p=np.zeros(6), p=p, s=s, mem=mem)
            s, mem = out["s_next"], out["mem_next"]
            codes.append(int(out["fault"][0]))
            q_k = plant.advance(q_k, out["omega"], 1e-3)
        return codes

    # one swing out and back: the command jumps, then returns; no oscillation
    assert all(c & FAULT_OSCILLATION == 0 for c in run([r, r + kick, r, r, r, r, r, r]))
    # the target alternating every period: the commands reverse every period and the robot stops
    codes = run([r + (kick if k % 2 else -kick) for k in range(40)])
    first = next(k for k, c in enumerate(codes) if c & FAULT_OSCILLATION)
    assert first < 10 and all(c & FAULT_OSCILLATION for c in codes[first:])


def test_a_noisy_start_is_averaged_before_the_robot_moves(config):
    """The step holds still until it has averaged settle_readings readings (the running mean from
    an unknown start, pcvcc.controller.kalman), then moves."""
    setup = setup_task(config, "ok-straight", plant="base-noise")
    layout = ParamLayout.for_arms(config.m)
    settle = int(setup.params[layout.field("settle_readings").offset])
    assert settle > 1   # the localiser's noise makes the design wait
    world = World(setup.config, setup.plant, setup.q0)
    s, mem = np.zeros(6), setup.initial_memory()
    moved = []
    for k in range(settle + 3):
        q_meas, seq = world.read()[:2]
        r_p, dr_p, ddr_p = (_arr(v) for v in setup.path(k * setup.h))
        out = step_call(setup.step, t=k * setup.h, q=q_meas, seq=seq, r_p=r_p, dr_p=dr_p, ddr_p=ddr_p,
                        p=setup.params, s=s, mem=mem)
        omega, s, mem = out["omega"], out["s_next"], out["mem_next"]
        assert out["fault"][0] == 0
        moved.append(bool(np.any(omega != 0)))
        world.advance(omega, setup.h)
    assert not any(moved[:settle - 1]) and all(moved[settle:])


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


def test_the_gains_are_designed_from_the_specs_and_overrides_are_kept(config, layout):
    task = config.task("ok-straight")
    gain_x = layout.field("gain_x")
    # the paper's law: exact sensors, nothing told: every gain 1, no bias learned, no lag
    p = task_parameters(config, task)
    assert np.all(p[gain_x.offset:gain_x.offset + gain_x.size] == 1.0)
    assert not np.any(p[layout.field("gain_b").offset:][:config.n_omega])
    assert not np.any(p[layout.field("lag_lead").offset:][:config.n_omega])
    # a told delay caps the gain at the rule's
    told = dataclasses.replace(config.controller, delay_periods=1)
    p = task_parameters(config, task, settings=told)
    assert np.all(p[gain_x.offset:gain_x.offset + gain_x.size] == robust_gain.robust_gain(1, 0.0, config.period))
    assert p[layout.field("ctl_delay").offset] == 1.0
    # encoders: the joints' gains fall with the resolution, the pose's stay 1
    coarse = dataclasses.replace(config.controller, encoder_rad=2 * np.pi / 2 ** 12)
    fine = dataclasses.replace(config.controller, encoder_rad=2 * np.pi / 2 ** 17)
    g12 = task_parameters(config, task, settings=coarse)[gain_x.offset:gain_x.offset + gain_x.size]
    g17 = task_parameters(config, task, settings=fine)[gain_x.offset:gain_x.offset + gain_x.size]
    assert np.all(g12[:3] == 1.0) and np.all(g12[3:] < g17[3:]) and np.all(g17[3:] < 1.0)
    # an override is kept as it is
    p = task_parameters(config, task, settings=dataclasses.replace(coarse, gain_joints=0.25))
    assert np.all(p[gain_x.offset + 5:gain_x.offset + gain_x.size] == 0.25)


@pytest.mark.parametrize("q_x, r", [(1e-14, 1e-10), (1e-12, 1e-14), (1e-10, 1e-10)])
def test_the_closed_form_gain_without_bias_drift_is_the_riccati_recursions_steady_state(q_x, r):
    from pcvcc.controller.kalman import steady_state
    k_x, k_b, S = steady_state(1e-3, q_x, 0.0, r)
    prior = q_x + r
    for _ in range(10 ** 6):     # the scalar recursion of a random walk read with noise
        new = prior - prior ** 2 / (prior + r) + q_x
        if abs(new - prior) <= 1e-15 * prior:
            break
        prior = new
    assert k_b == 0.0
    assert k_x == pytest.approx(prior / (prior + r), rel=1e-9) and S == pytest.approx(prior + r, rel=1e-9)
