"""The feedback's design on a lagging servo (pcvcc.controller.servo_design): the feed-forward and
the feedback split, the Lyapunov variance, the margin and the refusal."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from pcvcc.controller import command, robust_gain, servo_design
from pcvcc.controller.params import NO_ACCEL_LIMIT, ParamLayout, _lag_factors, task_parameters
from pcvcc.controller.servo_design import ServoRefused, design_group, lyapunov

H = 1e-3


def _lead(tau_s: float) -> float:
    return float(_lag_factors(np.array([tau_s]), H)["lag_lead"][0])


def test_lyapunov_solves_the_discrete_equation():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(6, 6))
    a *= 0.95 / max(abs(np.linalg.eigvals(a)))
    b = rng.normal(size=(6, 2))
    q = b @ b.T
    x = lyapunov(a, q)
    assert np.allclose(x, a @ x @ a.T + q, rtol=1e-10, atol=1e-12)


def test_the_full_lead_loop_is_the_former_law():
    # fb_lead = lead, fb_cut = 0 is u = omega + lead (omega - v): the matrices of the former rule
    tau = 10.0
    w = _lead(tau * H)
    for c in robust_gain.COVERED_C:
        old, _ = robust_gain.loop_matrices(c, 0.5, 1, 2, tau, tau)
        new, _ = robust_gain.loop_matrices(c, 0.5, 1, 2, tau, tau, fb_lead=w, fb_cut=0.0)
        assert np.allclose(old, new, rtol=1e-12, atol=1e-12)


def test_no_lag_is_the_papers_law_and_exact_readings_keep_the_full_lead(config):
    layout = ParamLayout.for_arms(config.m)
    task = config.task("ok-straight")
    P = layout.unpack(task_parameters(config, task))
    assert not np.any(P["fb_lead"]) and not np.any(P["fb_cut"]) and not np.any(P["lag_lead"])
    told = dataclasses.replace(config.controller, lag_s=(0.005,) * config.n_omega)
    P = layout.unpack(task_parameters(config, task, settings=told))
    assert np.array_equal(P["fb_lead"], P["lag_lead"]) and np.all(P["lag_lead"] > 5) and not np.any(P["fb_cut"])


def test_noisy_readings_take_the_lead_off_the_feedback_and_keep_the_whole_share_within_the_margin():
    # 16-bit encoders, 10 ms: the Kalman gain 0.0054 keeps the whole share within the margin
    tau, gain, r, q = 10.0, 0.0054, (9.6e-5) ** 2 / 12, (H * 1e-4 * 1.3) ** 2
    got = design_group(_lead(tau * H), tau, gain, 0, r, q, noisy=True, h=H)
    assert got is not None and got.fb_lead == 0.0 and got.fb_cut == 0.0
    assert got.radius <= servo_design.radius_limit(gain, H)
    # trusting the reading more (gain 0.5), the whole share without the lead leaves a servo twice as
    # slow ringing beyond the margin: a part of the lead, the first share that meets it, while the
    # feedback's noise on the command stays within FB_NOISE_MAX; over it, the share is cut, the first
    # cut that meets it
    assert servo_design._radius(0.5, 0, tau, 0.0, 0.0, 1, 2.0) > servo_design.radius_limit(0.5, H)
    quiet = design_group(_lead(tau * H), tau, 0.5, 0, r, q, noisy=True, h=H, sigma_x=1e-8)
    assert quiet is not None and 0.0 < quiet.fb_lead < _lead(tau * H) and quiet.fb_cut == 0.0
    assert quiet.radius <= servo_design.radius_limit(0.5, H)
    assert (1 + quiet.fb_lead) * 1e-8 / H <= servo_design.FB_NOISE_MAX
    sigma = 2 * servo_design.FB_NOISE_MAX * H / (1 + quiet.fb_lead)   # that lead: twice the limit
    loose = design_group(_lead(tau * H), tau, 0.5, 0, r, q, noisy=True, h=H, sigma_x=sigma)
    assert loose is not None and loose.fb_lead == 0.0 and loose.fb_cut == 0.5
    # a reading so noisy that even the whole share without a lead is over the limit: the share is cut
    # although the uncut loop meets the margin (12-bit encoders: less chatter and less error, measured)
    cut = design_group(_lead(tau * H), tau, gain, 0, r, q, noisy=True, h=H, sigma_x=1.5 * servo_design.FB_NOISE_MAX * H)
    assert cut is not None and cut.fb_lead == 0.0 and cut.fb_cut == 0.5
    # none quiet enough: the quietest feedback without a lead that meets the margin, not a refusal
    loud = design_group(_lead(tau * H), tau, gain, 0, r, q, noisy=True, h=H, sigma_x=1.0)
    assert loud is not None and loud.fb_lead == 0.0 and loud.fb_cut == servo_design.NOISY_CANDIDATES[-1][1]
    # the variance it reports is the Lyapunov solution's X_00 over the reading's and speed's variance
    a, b = robust_gain.loop_matrices(0.99, gain, 0, 0, tau, tau, fb_lead=0.0, fb_cut=0.0)
    x = lyapunov(a, b @ np.diag([r, q]) @ b.T)
    assert got.variance >= x[0, 0] / (r + q) * (1 - 1e-9)


def test_a_delay_and_a_long_lag_drop_the_lead_where_the_full_lead_is_unstable():
    # exact readings, 1 period of delay, 20 ms: one period later than told, the full lead diverges
    tau = 20.0
    gain = robust_gain.robust_gain(1, tau * H, H)
    full = servo_design._radius(gain, 1, tau, _lead(tau * H), 0.0, 1, 2.0)
    assert full > 1.0
    got = design_group(_lead(tau * H), tau, gain, 1, 0.0, 1e-14, noisy=False, h=H)
    assert got is not None and got.fb_lead < _lead(tau * H) and got.radius < 1.0


def test_a_lag_no_feedback_stabilises_is_refused_naming_the_servos_and_figures(config):
    told = dataclasses.replace(config.controller, lag_s=(2.0,) * config.n_omega, delay_periods=1)
    with pytest.raises(ServoRefused, match=r"wheels' servos cannot be stabilised: lag 2000 ms, delay 1 periods"):
        task_parameters(config, config.task("ok-straight"), settings=told)


def test_the_command_inverts_the_lag_model_for_the_feed_forward_alone():
    # omega = omega_ff (no feedback): the feed-forward's model velocity reaches omega_ff, and the
    # command with fb_lead = lead is the former u = omega + lead (omega - v) whatever the split
    n = 2
    f = _lag_factors(np.array([0.01, 0.01]), H)
    sym = ca.SX.sym
    omega, omega_ff, v_now, v_ff = sym("o", n), sym("of", n), sym("v", n), sym("vf", n)
    P = dict(lag_lead=ca.DM(f["lag_lead"]), lag_decay=ca.DM(f["lag_decay"]), fb_lead=sym("fl", n),
             fb_cut=ca.DM.zeros(n), first_lead=ca.DM.zeros(n), ramp_step=1.0, lag_span=ca.DM(f["lag_span"]), accel_limit=ca.DM([NO_ACCEL_LIMIT] * n),
             ramp_gain=ca.DM.zeros(n), ff_holdback=ca.DM.ones(n))
    cmd = command.shape(omega, omega_ff, ca.DM([-1e3] * n), ca.DM([1e3] * n), v_now, v_ff, ca.DM.zeros(n),
                        ca.DM(0), P, ca.DM(1))
    fn = ca.Function("c", [omega, omega_ff, v_now, v_ff, P["fb_lead"]], [cmd.u, cmd.v_ff])
    lead = f["lag_lead"]
    u, _ = fn([0.3, -0.2], [0.1, 0.05], [0.2, 0.1], [0.02, -0.01], lead)
    assert np.allclose(np.asarray(u).ravel(), np.array([0.3, -0.2]) + lead * (np.array([0.3, -0.2]) - [0.2, 0.1]),
                       rtol=1e-12)
    v = np.zeros(n)
    target = np.array([0.1, -0.05])
    for _ in range(200):
        _, v = fn(target, target, v, v, np.zeros(n))
        v = np.asarray(v).ravel()
    assert np.allclose(v, target, rtol=1e-9)
    assert math.isfinite(float(v[0]))
