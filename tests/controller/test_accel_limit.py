"""The acceleration limit the law is told (`accel_limit`, docs/actuators.md, "Servos that saturate
in acceleration"): read like lag_s, carried in p, and the command kept within it; and the
feed-forward's lag model after a longer hold."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pcvcc.config import load_config
from pcvcc.controller import command, estimator
from pcvcc.controller.params import NO_ACCEL_LIMIT, ParamLayout, _accel_values, _lag_factors, task_parameters
from pcvcc.errors import ConfigError

H = 1e-3
N = 3


def _config(tmp_path, text: str):
    path = tmp_path / "accel.toml"
    path.write_text('name = "accel"\nextends = "pcvcc:sim.toml"\n' + text)
    return load_config(path)


def test_the_law_is_told_a_limit_per_servo_and_none_by_default(config, tmp_path):
    layout = ParamLayout.for_arms(config.m)
    task = config.task("ok-straight")
    assert config.controller.accel_limit == ()
    P = layout.unpack(task_parameters(config, task))
    assert np.all(np.asarray(P["accel_limit"]) == NO_ACCEL_LIMIT)
    cfg = _config(tmp_path, "[controller]\naccel_limit = { wheels = 3.0, joints = 2.0 }\nlag_s = 0.01\n\n"
                            "[plants.told]\naccel_limit = 1.0\ncontroller = { accel_limit = [0.0, 5.0, 1.0, 1.0, 1.0, 1.0, "
                            "1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0] }\n")
    n = cfg.n_omega
    assert cfg.controller.accel_limit == (3.0, 3.0) + (2.0,) * (n - 2)
    P = layout.unpack(task_parameters(cfg, cfg.task("ok-straight")))
    assert np.asarray(P["accel_limit"]).ravel().tolist() == [3.0, 3.0] + [2.0] * (n - 2)
    assert np.allclose(np.asarray(P["lag_span"]), 0.01)   # max(tau, h)
    told = cfg.plant("told").controller
    P = layout.unpack(task_parameters(cfg, cfg.task("ok-straight"), settings=told))
    # 0 is none: p carries NO_ACCEL_LIMIT there
    assert np.asarray(P["accel_limit"]).ravel().tolist() == [NO_ACCEL_LIMIT, 5.0] + [1.0] * (n - 2)
    with pytest.raises(ConfigError, match="accel_limit"):
        _config(tmp_path, "[controller]\naccel_limit = -1.0\n")


def _shape_function(lag: np.ndarray, accel: np.ndarray, fb_lead: float = 0.0):
    """command.shape over N servos with the lag factors of `lag` [s] and limits `accel` (0: none),
    as a Function of (omega, omega_ff, v_now, v_ff, bias, u_prev, one_period) -> (u, v_ff)."""
    f = _lag_factors(lag, H)
    P = dict(lag_lead=ca.DM(f["lag_lead"]), lag_decay=ca.DM(f["lag_decay"]), lag_span=ca.DM(f["lag_span"]),
             fb_lead=ca.DM(fb_lead * f["lag_lead"]), fb_cut=ca.DM.zeros(N), first_lead=ca.DM.zeros(N), ramp_step=1.0,
             **{k: ca.DM(v) for k, v in _accel_values(tuple(accel), lag, H).items()})
    sym = [ca.SX.sym(k, N) for k in ("omega", "omega_ff", "v_now", "v_ff", "bias", "u_prev")]
    one = ca.SX.sym("one")
    cmd = command.shape(sym[0], sym[1], ca.DM([-1.5] * N), ca.DM([1.5] * N), sym[2], sym[3], sym[4], ca.DM(0), P,
                        one)   # (u_prev: the no-lag model's v = u_prev + b, which the callers pass as v_now)
    fn = ca.Function("shape", sym + [one], [cmd.u, cmd.v_ff])
    return lambda *args: tuple(np.asarray(x).ravel() for x in fn(*args)), f


def test_the_command_keeps_each_servos_acceleration_within_its_limit():
    """No lag: the command changes by at most accel_limit h a period (from the model's v = u_prev
    + b). A 10 ms lag: |u + b - v| <= accel_limit tau, the servo's acceleration (u + b - v)/tau at
    the period's start. A servo with no limit gets the command unchanged."""
    accel = np.array([2.0, 2.0, 0.0])
    # no lag: wanted 1 rad/s from 0.2 (its model velocity), sag b = -0.01 (u + b - v is what counts)
    fn, _ = _shape_function(np.zeros(N), accel)
    v, b = np.array([0.2, -0.3, 0.2]), np.array([-0.01, 0.0, 0.0])
    u, _ = fn([1.0, -1.0, 1.0], [1.0, -1.0, 1.0], v, v, b, v - b, 1)
    assert np.allclose(u + b - v, [2.0 * H, -2.0 * H, 0.8], rtol=1e-12)
    # lag 10 ms: the lead wants far more; the limit holds u + b - v at accel tau = 0.02 rad/s
    fn, f = _shape_function(np.full(N, 0.01), accel)
    u, _ = fn([0.5, -0.5, 0.21], [0.5, -0.5, 0.21], [0.2] * N, [0.2] * N, np.zeros(N), [0.2] * N, 1)
    # (the lead wants 0.5 + lead 0.3, about 4 rad/s, and -1.5 on the box's edge)
    assert np.isclose(u[0] - 0.2, 0.02, rtol=1e-12) and np.isclose(u[1] - 0.2, -0.02, rtol=1e-12)
    assert np.isclose(u[2], 0.21 + f["lag_lead"][2] * 0.01, rtol=1e-12)   # no limit: the lead's command


def test_the_feed_forwards_lag_model_sees_what_the_limit_held_back():
    """Held back by the limit, the feed-forward's model velocity is the lag model of the command
    actually sent (the estimator's model of the whole): it falls behind omega_ff, and the next
    period's lead catches up within the limit."""
    fn, f = _shape_function(np.full(N, 0.01), np.array([2.0, 0.0, 0.0]))
    u, v_ff = fn([0.5, 0.21, 0.21], [0.5, 0.21, 0.21], [0.2] * N, [0.2] * N, np.zeros(N), [0.2] * N, 1)
    decay = f["lag_decay"]
    assert np.isclose(u[0], 0.22, rtol=1e-12)
    # the model of the command sent, = estimator.predict's v for it, for the held and the free servos
    assert np.allclose(v_ff, u + (0.2 - u) * decay, rtol=1e-12)
    assert v_ff[0] < 0.21


def test_after_a_longer_hold_the_feed_forwards_model_is_settled_at_the_command_held(config):
    """Held for several periods (one_period = 0) the command has no lead, and the estimator's
    predictor takes the servo as settled at it (estimator.predict). The feed-forward's model does
    the same: before, it was advanced with the lead-applied u_ff and one period's decay, and so
    disagreed with the estimator's model of the same, purely feed-forward command. Over one
    period both are the lag's decay."""
    fn, f = _shape_function(np.full(N, 0.01), np.zeros(N), fb_lead=1.0)
    q, b = ca.DM.zeros(5), ca.DM.zeros(5)   # the platform alone: its pose and two wheels
    omega = np.array([0.3, -0.1, 0.2])
    v = np.array([0.25, -0.05, 0.1])
    for one_period, dt in ((0, 5 * H), (1, H)):
        u, v_ff = fn(omega, omega, v, v, np.zeros(N), v, one_period)
        if not one_period:
            assert np.array_equal(u, omega)   # no lead over a longer hold
        P = dict(lag_avg=ca.DM(f["lag_avg"][:2]), lag_decay=ca.DM(f["lag_decay"][:2]), ramp_gain=ca.DM.zeros(2))
        # the estimator's model of the wheels' part: from v, the command u held for dt
        _, v_est = estimator.predict(q, ca.DM(v[:2]), ca.DM(u[:2]), b, P, config.platform, dt, one_period)
        assert np.allclose(v_ff[:2], np.asarray(v_est).ravel(), rtol=1e-14, atol=0)
    # the former update, u_ff + (v_ff - u_ff) decay with the lead on, is not settled at the command
    u_ff = omega + f["lag_lead"] * (omega - v)
    assert not np.allclose(u_ff + (v - u_ff) * f["lag_decay"], omega, rtol=1e-3)


_PLANTS = """
[plants.told]
accel_limit = 0.2
controller = { accel_limit = 0.2 }

[plants.untold]
accel_limit = 0.2

[plants.lag10]
lag_s = 0.01
controller = { lag_s = 0.01 }

[plants.lag10-accel2]
lag_s = 0.01
accel_limit = 2.0
controller = { lag_s = 0.01, accel_limit = 2.0 }

[plants.accel2]
accel_limit = 2.0
controller = { accel_limit = 2.0 }

[plants.accel2-untold]
accel_limit = 2.0
"""


def _run(cfg, plant: str, steps: int):
    from pcvcc.backends.python import run_python
    from pcvcc.backends.setup import setup_task

    return run_python(setup_task(cfg, "ok-straight", plant=plant), steps=steps)


def test_closed_loop_the_told_limit_shapes_every_command_and_a_lag_keeps_its_figure(tmp_path):
    """ok-straight's commands pass 0.2 rad/s^2 from t = 2.18 s: told that limit (no lag), every
    command changes by at most 0.2 h a period, and told nothing they do not. A 10 ms lag told 2
    rad/s^2 (ok-straight needs 1.75, up to t = 4.63 s): the servo never reaches its limit, and the
    run is the lag's run without one: the same commands and errors to the bit, the configuration
    within the plant's rounding (its capped formula, v + (free - v), is not free's to the last bit:
    1e-24 rad measured) (docs/actuators.md)."""
    cfg = _config(tmp_path, _PLANTS)
    h = cfg.period
    rates = {p: np.abs(np.diff(_run(cfg, p, 2500).block("omega"), axis=0)).max() / h for p in ("told", "untold")}
    assert rates["told"] <= 0.2 * (1 + 1e-9) < 0.25 < rates["untold"]
    lag, limited = (_run(cfg, p, 4800) for p in ("lag10", "lag10-accel2"))
    for block in ("omega", "track_err", "fault"):
        assert np.array_equal(lag.block(block) if block == "omega" else lag.col(block),
                              limited.block(block) if block == "omega" else limited.col(block)), block
    q = slice(1, 1 + cfg.nq)   # the true configuration's columns
    assert np.allclose(lag.data[:, q], limited.data[:, q], rtol=0, atol=1e-15) and lag.col("fault").max() == 0


def test_closed_loop_a_told_limit_the_path_nearly_needs_tracks_to_the_ideal_figure(tmp_path):
    """ok-straight's joint 3 needs 1.75 rad/s^2 at t = 4.63 s, near its servos' 2 rad/s^2: told the
    limit, the command's lead over the ramp (the feed-forward's change, exact where the path
    accelerates steadily) tracks within 1 % of the plant without a limit over the stretch where the
    error peaks (5.59e-7 against 5.56e-7 m measured); told nothing, the ramp's shortfall costs more
    than half again (docs/actuators.md)."""
    cfg = _config(tmp_path, _PLANTS)
    steps = 4700   # past the error's peak, t = 4.60-4.62 s
    peak = {p: _run(cfg, p, steps).col("track_err").max() for p in ("ideal", "accel2", "accel2-untold")}
    assert peak["accel2"] <= 1.01 * peak["ideal"]
    assert peak["accel2-untold"] >= 1.5 * peak["ideal"]


def test_a_servo_faster_than_a_period_is_commanded_past_its_ramp():
    """A servo without lag at its limit a ramps to a new command for |x|/a (x = u + b - v) and
    falls short of the period's displacement by x|x|/(2a). Told its limit, its command leads the
    ramp: x - x|x|/(2 a h) = y, the change the law wants (first order, x = y + g y|y|, g = 1/(2 a h):
    its ramp makes y short by (2 + g|y|)(g y)^2 of y). A lagging servo and one with no limit get no lead (gain 0)."""
    accel, lag = np.array([2.0, 2.0, 0.0]), np.array([0.0, 0.01, 0.0])
    values = _accel_values(tuple(accel), lag, H)
    assert values["ramp_gain"] == [1.0 / (2 * 2.0 * H), 0.0, 0.0]
    fn, _ = _shape_function(np.zeros(N), np.array([2.0, 2.0, 0.0]))
    g = 1.0 / (2 * 2.0 * H)
    v, y = 0.2, 0.4 * 2.0 * H   # the law wants 0.4 of the period's reach: the ramp takes 0.4 h and more
    u, _ = fn([v + y] * N, [v + y] * N, [v] * N, [v] * N, np.zeros(N), [v] * N, 1)
    x = u[0] - v
    made = x - g * x * abs(x)   # the ramp's displacement over the period, per h, less v's
    z = g * y
    assert abs(made / y - 1) <= (2 + z) * z ** 2 * (1 + 1e-9) < 0.1 < z   # (without the lead: short by g y = 0.2)
    assert u[2] == v + y   # no limit: the command the law wants, to the bit


def test_a_steady_path_acceleration_near_the_limit_is_tracked_with_no_steady_error():
    """A path accelerating steadily at A = 0.875 a (ok-straight's j3 at 2 rad/s^2) commanded to a
    servo without lag that ramps at its limit a, the law's implicit feedback closing half the error
    a period. Told its limit, the command leads the ramp by the shortfall of the feed-forward's own
    change per period, which is the servo's change once it follows: the error goes to 0 and the
    servo's velocity settles (a lead on the law's whole y, the ramp's inverse, would multiply the
    velocity's error by -7 a period there). Told nothing, the shortfall stays an error."""
    a, A, c = 2.0, 0.875 * 2.0, 0.5
    fn, _ = _shape_function(np.zeros(N), np.array([a, 0.0, 0.0]))
    v = np.zeros(N)
    x_true = np.zeros(N)
    v_ff = np.zeros(N)
    changes = []
    for k in range(300):
        path_now, path_next = (A * (t * H) ** 2 / 2 for t in (k, k + 1))
        omega_ff = np.full(N, (path_next - path_now) / H)
        omega = omega_ff + c * (path_now - x_true) / H
        u, v_ff = fn(omega, omega_ff, v, v_ff, np.zeros(N), v, 1)
        x = np.clip(u - v, -a * H, a * H)
        x[2] = u[2] - v[2]   # the third servo has no limit: the ideal one
        shortfall = np.where([True, True, False], x * np.abs(x) / (2 * a), 0.0)
        x_true = x_true + (v + x) * H - shortfall
        changes.append(x[0])
        v = v + x
    err = np.abs(A * (300 * H) ** 2 / 2 - x_true)
    per_period = (A * H) ** 2 / (2 * a)   # the ramp's shortfall a period at the path's change
    assert err[0] <= 1e-6 * per_period and err[2] <= 1e-6 * per_period
    assert err[1] >= 0.5 * per_period / c   # told nothing: about the shortfall over the feedback's share
    assert abs(changes[-1] - A * H) <= 1e-9 * A * H and abs(changes[-2] - A * H) <= 1e-9 * A * H


def test_the_predictor_follows_the_ramp_of_a_servo_told_its_limit(config):
    """The estimator's predictor of a servo without lag told its limit: it ends the period at
    its command (|x| <= a h) and has moved x|x|/(2a) less than the command held from the start,
    as the plant's capped servo (pcvcc.tasks.world.servo_step) moves."""
    from pcvcc.tasks.world import NO_LIMIT, servo_step

    n, nq, a = config.n_omega, config.nq, 2.0
    v0 = np.linspace(-0.3, 0.3, n)
    u = v0 + np.linspace(-0.9, 0.9, n) * a * H   # up to 0.9 of the period's reach
    w = dict(lag_half=np.zeros(n), vel_limit=np.full(n, NO_LIMIT), accel=np.full(n, a), slip=0.0)
    q_next, v_next = servo_step(np.zeros(nq), v0, u, w, H, config.platform)
    P = dict(lag_avg=ca.DM.zeros(n), lag_decay=ca.DM.zeros(n),
             ramp_gain=ca.DM(_accel_values((a,) * n, np.zeros(n), H)["ramp_gain"]))
    moved, v_est = estimator.servo_motion(ca.DM(v0), ca.DM(u), ca.DM.zeros(nq), P, H, 1)[0], None
    moved = np.asarray(moved).ravel()
    held = u * H   # the command held from the start: what the predictor took before
    plant = q_next[5:]
    assert np.allclose(v_next, u, rtol=0, atol=1e-15)
    shortfall = np.abs(held[2:] - plant)
    assert shortfall.max() > 1e-7   # the ramp's shortfall is there to be modelled
    assert np.abs(moved[2:] - plant).max() <= 0.05 * shortfall.max()
