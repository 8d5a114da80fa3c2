"""The first move after the settling readings (docs/actuators.md, "The first move"): the joints'
first-move lead (pcvcc.controller.servo_design.first_move_lead) and the recovery ramp on the
velocity the servos should reach, the lead inverting the lag after it (pcvcc.controller.command)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from pcvcc.controller import command
from pcvcc.controller.params import NO_ACCEL_LIMIT, ParamLayout, _lag_factors, task_parameters
from pcvcc.controller.servo_design import FIRST_MOVE_NOISE_MAX, first_move_lead

H = 1e-3
STEP = 0.1   # the recovery ramp's step [rad/s per period]


def _shape(lag_s: float, fb_lead: float, first_lead: float):
    """command.shape of one servo as a Function of (omega, omega_fb part, v_now, ramping) -> u."""
    f = _lag_factors(np.array([lag_s]), H)
    P = dict(lag_lead=ca.DM(f["lag_lead"]), lag_decay=ca.DM(f["lag_decay"]), lag_span=ca.DM(f["lag_span"]),
             fb_lead=ca.DM([fb_lead]), fb_cut=ca.DM.zeros(1), first_lead=ca.DM([first_lead]), ramp_step=STEP,
             accel_limit=ca.DM([NO_ACCEL_LIMIT]), ramp_gain=ca.DM.zeros(1), ff_holdback=ca.DM.ones(1))
    omega, v_now, ramping = ca.SX.sym("omega"), ca.SX.sym("v"), ca.SX.sym("ramping")
    # the feed-forward 0 and its model at rest: the whole omega is the feedback's
    cmd = command.shape(omega, ca.DM(0), ca.DM(-1.5), ca.DM(1.5), v_now, ca.DM(0), ca.DM(0), ramping, P, ca.DM(1))
    fn = ca.Function("shape", [omega, v_now, ramping], [cmd.u])
    return (lambda *a: float(fn(*a))), f


def test_the_ramp_bounds_the_servos_velocity_and_the_lead_inverts_the_lag_after_it():
    # a 5 ms servo at rest, the law wanting 1 rad/s at once: with the first move's full lead the
    # servo's lag model velocity moves towards the ramped target by at most the step a period,
    # the command stepping by more than the step (the lead's extra, bounded by the step too)
    lead = float(_lag_factors(np.array([0.005]), H)["lag_lead"][0])
    fn, f = _shape(0.005, 0.0, lead)
    decay = float(f["lag_decay"][0])
    v, u_prev = 0.0, 0.0
    for k in range(5):
        u = fn(1.0, v, 1.0)
        v_next = u + (v - u) * decay
        assert abs(v_next - v) <= STEP * (1 + 1e-9) and v_next > v
        assert abs(u - (v + STEP)) <= STEP * (1 + 1e-12)   # the lead's extra is bounded by the step
        if k == 0:
            assert u - u_prev > STEP   # the command steps past the ramp, its servo does not
        v, u_prev = v_next, u


def test_without_the_ramp_the_first_lead_is_off_to_the_bit():
    lead = float(_lag_factors(np.array([0.01]), H)["lag_lead"][0])
    with_first, _ = _shape(0.01, 0.0, lead)
    without, _ = _shape(0.01, 0.0, 0.0)
    for omega, v in ((0.3, 0.1), (-0.7, 0.2), (1.2, -0.4)):
        assert with_first(omega, v, 0.0) == without(omega, v, 0.0) == omega   # no lead on the feedback


def test_without_lag_the_ramp_is_the_commands_from_the_previous_one():
    # no lag: the model's v is the previous command (plus the sag), the ramp moves the command by the step
    fn, _ = _shape(0.0, 0.0, 0.0)
    assert fn(1.0, 0.2, 1.0) == 0.2 + STEP and fn(-1.0, 0.2, 1.0) == 0.2 - STEP and fn(0.25, 0.2, 1.0) == 0.25


def test_the_first_move_lead_is_given_only_to_a_quiet_enough_feedback():
    lead = 6.27
    assert first_move_lead(lead, 0.0, 0.0, H) == lead   # exact readings
    quiet = FIRST_MOVE_NOISE_MAX * H / (1 + lead)
    assert first_move_lead(lead, 0.0, 0.99 * quiet, H) == lead
    assert first_move_lead(lead, 0.0, 1.01 * quiet, H) == 0.0
    assert first_move_lead(lead, 0.25 * lead, 1.01 * quiet, H) == 0.25 * lead   # the designed lead kept
    assert first_move_lead(0.0, 0.0, 0.0, H) == 0.0   # no lag


def test_the_plants_first_move_leads(config):
    """delay1-lag5-noise's and lag 10 ms + 16-bit encoders' joints get their full lead in the first
    move (their wheels keep the designed one); 12-bit encoders at 5 ms are too noisy for it; exact
    readings have the full lead already (nothing added)."""
    layout = ParamLayout.for_arms(config.m)
    task = config.task("ok-straight")

    def params(plant: str | None = None, **told):
        settings = config.plant(plant).controller if plant else dataclasses.replace(config.controller, **told)
        return layout.unpack(task_parameters(config, task, settings=settings))

    n = config.n_omega
    for P in (params("delay1-lag5-noise"), params("lag10-encoders16")):
        assert np.array_equal(P["first_lead"][2:], P["lag_lead"][2:]) and not np.any(P["fb_lead"])
        assert not np.any(P["first_lead"][:2])
    P = params(lag_s=(0.005,) * n, encoder_rad=2 * np.pi / 2 ** 12)
    assert not np.any(P["first_lead"])
    P = params("lag5")
    assert not np.any(P["first_lead"]) and np.array_equal(P["fb_lead"], P["lag_lead"])
