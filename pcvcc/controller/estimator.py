"""The estimator: the configuration now, from a reading that may be late, noisy or missing.

The paper has a perfect plant; a robot's reading arrives some periods old, its encoders are
quantised, its localiser noisy, its servos lag and sag. The step keeps an estimate of the
configuration and, per channel, of the rate its model gets wrong (a bias: servo sag, platform
slip), and does two things each period:

* the predictor: the estimate of the previous call is carried over the time that really passed
  since then (t - t_prev: a jittery loop is predicted with the time it took) by what the servos
  did with the last command through the lag model v' = (u - v)/tau, plus the learned bias; the
  platform moves along the arc of its wheels (pcvcc.tasks.world.arc_pose, the odometry's formula);
* the correction: a fresh reading (its `seq` changed) taken `age` periods ago (the input; the
  configured delay when it says -1) is compared with the estimate of the call it was taken at,
  and its innovation corrects the estimate now (and with it the history, which is kept as what the
  estimate moved by since each older call: the correction is counted once) and each servo's bias, by the steady-state Kalman gains of pcvcc.controller.kalman. Until
  the estimate has settled, a gain of 1/n at the n-th reading (the running mean, a Kalman gain
  from an unknown start) takes over.

Exact, fresh readings give gain 1: the estimate is the reading, the paper's law.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from pcvcc.controller import linalg
from pcvcc.controller.faults import INPUT_LIMIT
from pcvcc.controller.memory import READINGS_CAP
from pcvcc.tasks.world import CASADI, arc_pose


@dataclass(frozen=True)
class Estimate:
    """What the estimator hands on (SX expressions).

    Attributes:
        ok: 1 when its inputs (t, q, age, seq, hold) are finite and within INPUT_LIMIT.
        fresh: 1 when the reading is fresh and usable (its age within the history).
        periods: how long this command will be held [periods] (the input `hold`, 1 when unusable).
        q_now: the configuration now (nq).
        v_now: the servos' velocities now by the lag model (n) [rad/s].
        bias: each entry's learned rate shortfall (nq): the pose's slip [m/s, rad/s], the servos'
            sag [rad/s], after this reading.
        settled: 1 once the running mean has taken in settle_readings readings.
        innov: the largest squared innovation over its expected spread (0 without a fresh reading),
            the spread widened by the step allowance (pcvcc.controller.monitor_design).
        scored: 1 when the reading is fresh and the estimate had settled before it (its
            innovation is scored by the monitors).
        servo_innov: the servos' entries of the innovation (n) [rad] (read only where scored).
        phi: each servo's lag regressor (n) [rad/s]: the prior's error per second of a lag its
            model lacks, the model's velocity less what the estimate has taken in of it
            (pcvcc.controller.monitor_design).
        motion: each servo's modelled displacement over the period (n) [rad].
        memory: the estimator's fields of the next memory (readings, last_seq, stale, t_prev,
            bias, v_est, q_est, q_moved, mis_taken).
    """

    ok: ca.SX
    fresh: ca.SX
    periods: ca.SX
    q_now: ca.SX
    v_now: ca.SX
    bias: ca.SX
    settled: ca.SX
    innov: ca.SX
    scored: ca.SX
    servo_innov: ca.SX
    phi: ca.SX
    motion: ca.SX
    memory: dict


def servo_motion(v_est: ca.SX, u_prev: ca.SX, bias: ca.SX, P: dict, dt: ca.SX,
                 one_period: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(displacement, u_eff, gap) of the servos over dt, the command u_prev held: over one period
    the servo's velocity is u + (v - u) e^(-t/tau), so its displacement is u dt + (v - u) lag_avg
    dt; a period of another length than h (a long hold) is taken as settled (the lag is a few
    periods at most). The servo follows the command plus its learned bias (sag), u_eff = u + b.
    A servo faster than a period told its limit a (ramp_gain = 1/(2 a h), else 0) ramps from v to
    u_eff in |u_eff - v|/a and moves (u_eff - v)|u_eff - v|/(2a) less (pcvcc.tasks.world's capped
    servo; pcvcc.controller.command leads the ramp by as much)."""
    # the servo follows the command plus its learned shortfall: that is what its velocity lags
    # towards (and what the command's lead compares the wanted velocity with)
    u_eff = u_prev + bias[3:]
    gap = one_period * (v_est - u_eff)
    return (u_eff + gap * P["lag_avg"] + P["ramp_gain"] * gap * ca.fabs(gap)) * dt, u_eff, gap


def predicted_motion(q_est: ca.SX, v_est: ca.SX, u_prev: ca.SX, bias: ca.SX, P: dict, platform, dt: ca.SX,
                     one_period: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(how far the configuration moves, the servo velocities) over dt, the command u_prev held:
    the servos by their lag model (servo_motion), the platform along the arc of its wheels'
    displacements (exact for constant rates)."""
    disp, u_eff, gap = servo_motion(v_est, u_prev, bias, P, dt, one_period)
    # the platform along its wheels' arc (drawn from the origin at its heading: the arc's own
    # motion), and the rate its pose falls short of that by (slip)
    start = ca.vertcat(0, 0, q_est[2])
    pose = arc_pose(start, disp[0], disp[1], platform, CASADI) - start + bias[0:3] * dt
    return ca.vertcat(pose, disp), u_eff + gap * P["lag_decay"]


def predict(q_est: ca.SX, v_est: ca.SX, u_prev: ca.SX, bias: ca.SX, P: dict, platform, dt: ca.SX,
            one_period: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The configuration and servo velocities dt later, the command u_prev held (the predictor,
    predicted_motion)."""
    moved, v_now = predicted_motion(q_est, v_est, u_prev, bias, P, platform, dt, one_period)
    return q_est + moved, v_now


def _history(q_moved: ca.SX, nq: int, max_delay: int) -> list[ca.SX]:
    """The memory's history (pcvcc.controller.memory, q_moved): entry j, what the estimate moved by
    from the call j + 2 periods back to the previous call."""
    return [q_moved[j * nq:(j + 1) * nq] for j in range(max(0, max_delay - 1))]


def _estimate_then(q_prior: ca.SX, q_est: ca.SX, moved: ca.SX, hist: list, is_age: list) -> ca.SX:
    """The estimate at the call a reading `age` periods old was taken at, corrected as the estimate
    since: now (q_prior), the previous call (q_est), or older (q_est less what it moved by since).
    is_age: the 0/1 flags age == d, at most one of them 1 (with none, the reading is unused).

    The history is kept as motions from each older call to the previous one: a correction moves
    every estimate alike and leaves them unchanged, and the select is one product per candidate
    (exact: the weights are 0 or 1)."""
    if len(is_age) == 1:
        return q_prior
    back = sum((is_age[d + 2] * h for d, h in enumerate(hist)), ca.SX.zeros(q_est.shape[0]))
    return q_est + is_age[0] * moved - back


def estimate(t: ca.SX, q_meas: ca.SX, age: ca.SX, seq: ca.SX, hold: ca.SX, P: dict, M: dict, platform,
             h: float, max_delay: int) -> Estimate:
    """The estimator's stage of the step (module docstring).

    Args:
        t [s], q_meas (nq), age [periods], seq, hold [periods]: the step's inputs.
        P: the parameters, unpacked; M: the memory, unpacked.
        platform: the platform's geometry; h: the control period [s].
        max_delay: the longest age the history covers [periods].
    """
    ok = linalg.within(INPUT_LIMIT, t, q_meas, age, seq, hold)
    periods = ca.if_else(ok * (hold >= 1), hold, 1)   # (hold may be NaN: a select, not a blend)
    # the time since the previous call, when it is one: the nominal hold otherwise (the first call)
    elapsed = t - M["t_prev"]
    dt_ok = ok * (M["readings"] > 0) * (elapsed > 0) * (elapsed <= 2 * periods * h)
    dt = ca.if_else(dt_ok, elapsed, periods * h)
    moved, v_now = predicted_motion(M["q_est"], M["v_est"], M["u_prev"], M["bias"], P, platform, dt, dt < 1.5 * h)
    q_prior = M["q_est"] + moved

    # the estimate at the call the reading was taken at: now, the previous call, or older
    nq = q_prior.shape[0]
    hist = _history(M["q_moved"], nq, max_delay)
    a = ca.if_else(age >= 0, age, P["ctl_delay"])
    is_age = [a == d for d in range(min(max_delay, 1) + 1 + len(hist))]
    then = _estimate_then(q_prior, M["q_est"], moved, hist, is_age)
    fresh = ok * (seq != M["last_seq"]) * linalg.any_of(is_age)
    innovation = ca.if_else(ok, q_meas, 0) - then   # (q may be NaN: nothing of it enters unchecked)

    n = M["readings"] + fresh
    settled = n >= P["settle_readings"]
    g = fresh * ca.fmax(P["gain_x"], 1 / ca.fmax(n, 1))
    shift = g * innovation
    q_now = q_prior + shift
    # learned and scored once the estimate had settled before this reading (the first readings
    # have no prior: their innovation is the start, not a servo's shortfall)
    prior = fresh * (M["readings"] >= P["settle_readings"])
    # each channel's shortfall (a servo's sag, the platform's slip), learned from its innovation:
    # at first as the running mean of the scored readings' rates (gain 1/(k dt) at the k-th, the
    # Kalman gain of a bias the start knows nothing of: a sag is learned within a period instead
    # of the steady-state gain's 1/gain_b), then by the steady-state gain
    k = ca.fmax(M["readings"] - P["settle_readings"] + 1, 1)
    gain_b = ca.fmax(P["gain_b"], (P["gain_b"] > 0) / (k * dt))
    bias = linalg.clamp(M["bias"] + (prior * gain_b) * innovation, -P["bias_max"], P["bias_max"])
    # the spread widened by what servos slower than told may still owe of their commands' changes
    # (the pose moves with the wheels); the mismatch monitor's regressor and its sensitivity, the
    # estimate's own correction applied to it (pcvcc.controller.monitor_design)
    owed = ca.vertcat(ca.repmat(M["step_wheels"], 5, 1), ca.repmat(M["step_joints"], nq - 5, 1))
    z = innovation / (P["innov_sigma"] + P["step_scale"] * owed)
    innov = prior * ca.mmax(z * z)
    phi = v_now - M["mis_taken"]
    motion = servo_motion(M["v_est"], M["u_prev"], M["bias"], P, dt, dt < 1.5 * h)[0]   # (the predictor's, merged)
    memory = dict(
        readings=ca.fmin(n, READINGS_CAP), last_seq=ca.if_else(ok, seq, M["last_seq"]),
        stale=(1 - fresh) * (M["stale"] + periods), t_prev=ca.if_else(ok, t, M["t_prev"]),
        bias=bias, v_est=v_now, q_est=q_now,
        q_moved=ca.vertcat(*[moved] + [moved + back for back in hist[:-1]]) if hist else ca.SX(0, 1),
        mis_taken=M["mis_taken"] + g[3:] * phi)
    return Estimate(ok=ok, fresh=fresh, periods=periods, q_now=q_now, v_now=v_now, bias=bias, settled=settled,
                    innov=innov, scored=prior, servo_innov=innovation[3:], phi=phi, motion=motion, memory=memory)
