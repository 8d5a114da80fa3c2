"""The command shaping: from the velocity the law wants over the period to what the servos get.

* Lagging servos (docs/actuators.md): omega is split into what is known exactly, the path's
  feed-forward omega_ff = K's+ and the criterion's null-space motion (pcvcc.controller.law), and
  the feedback on the estimate, omega_fb = omega - omega_ff.
  The feed-forward goes through the inverse of the servo's lag model, with the model's own state
  v_ff (what the feed-forward's part of the commands made of the servos):
  u_ff = (omega_ff - w v_ff)/(1 - w) = omega_ff + lead (omega_ff - v_ff) (pcvcc.controller.params
  explains w). The feedback carries the sensors' noise: the full lead (about tau/h) would multiply
  it ~tau/h times, so it gets its own, designed with the share it passes on
  (pcvcc.controller.servo_design): u_fb = omega_fb + fb_lead (omega_fb - v_fb) - fb_cut omega_fb,
  v_fb = v - v_ff. With fb_lead = lead and fb_cut = 0 this is the lead on the whole omega; with
  no lag every factor is 0 and u = omega, the paper's law.
* Sag: the estimator learns each servo's rate shortfall b (pcvcc.controller.estimator); the
  command adds it back, u - b (integral action through the estimator's bias; its stability rule
  is the Kalman filter's: docs/theory.md, "Closer to the path", a disturbance estimate for servo sag), bounded by bias_max so that a
  stalled joint cannot wind it up.
* Acceleration limit (docs/actuators.md, "Servos that saturate in acceleration"): by the lag
  model a servo at velocity v commanded u accelerates at (u + b - v)/tau, fastest at the period's
  start (its response u + b + (v - u - b) e^(-t/tau) is steepest there). So |u + b - v| <=
  accel_limit tau keeps its acceleration within the limit all through the period (the servo never
  hits it and follows the lag model exactly). A servo faster than a period (tau < h, no lag:
  v = u_prev + b) cannot be held to the limit within a period by any held command; there the
  bound is its velocity's change per period, |u + b - v| <= accel_limit h (the command's change
  per period without lag). Both: |u + b - v| <= accel_limit lag_span, lag_span = max(tau, h).
  A servo faster than a period at its limit ramps: it reaches a new command only after |x|/a,
  x = u + b - v, and falls short of the period's displacement by x|x|/(2a). Told a limit, its
  command leads the ramp: x - x|x|/(2 a h) = y, y the velocity change the law wants over the
  period (ramp_lead; p's ramp_gain = 1/(2 a h), 0 for lagging servos and where no limit is told).
  The feed-forward's lag model sees what the limit held back. The box [lo, hi] (velocity bounds,
  joint limits) has the last word.
* Recovery: after a stop (a stale reading, a non-finite input, the estimate settling) the command
  ramps back from where the servos were by at most ramp_step per period, for as many periods as
  the widest command needs to cross its box, instead of jumping to the law's catch-up command: a
  stop alone never looks like an oscillation.
Every command stays inside the period's box [lo, hi].
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from pcvcc.controller import linalg
from pcvcc.controller.params import BIG

RAMP_OFF = BIG   # the ramp's step when no ramp is on: beyond every bound [rad/s]


@dataclass(frozen=True)
class Command:
    """The shaped command (SX expressions).

    Attributes:
        u: the servos' commands (n) [rad/s], inside [lo, hi].
        active: +1 where u sits on its upper bound, -1 on its lower, 0 inside (n).
        v_ff: the feed-forward's lag-model velocity at the end of the period (n) [rad/s].
    """

    u: ca.SX
    active: ca.SX
    v_ff: ca.SX


def accel_reach(P: dict) -> ca.SX:
    """How far each servo's command may stand from where its lag model sends it, |u + b - v|, for
    its acceleration to stay within accel_limit: accel_limit max(tau, h) (module docstring) [rad/s]."""
    return P["accel_limit"] * P["lag_span"]


def ramp_lead(y: ca.SX, gain: ca.SX) -> ca.SX:
    """How far a servo faster than a period must be commanded past the velocity change y the law
    wants over the period, for its ramp to make y's displacement (module docstring): x - y with
    x - gain x|x| = y, gain = 1/(2 accel_limit h), to first order: x = y + gain y|y| (its ramp
    makes y short by (2 + gain |y|)(gain y)^2 of y, 9 % at |y| = 0.4 accel_limit h; the exact
    root 2y/(1 + sqrt(1 - 4 gain |y|)) costs 6 more operations a servo and tracked worse on
    ok-straight, 9.4e-7 m against 7.65e-7: docs/actuators.md). 0 to the bit where gain is 0 (no
    limit told, or a lag)."""
    return gain * y * ca.fabs(y)


def shape(omega: ca.SX, omega_ff: ca.SX, lo: ca.SX, hi: ca.SX, v_now: ca.SX, v_ff: ca.SX, bias: ca.SX,
          u_prev: ca.SX, ramping: ca.SX, P: dict, one_period: ca.SX) -> Command:
    """The command for the law's omega (module docstring).

    Args:
        omega, lo, hi: the law's velocity and its box (n) [rad/s]; omega_ff: its feed-forward part (n).
        v_now: the servos' velocities now by the lag model (n); v_ff: the feed-forward's share of
            them (n); bias: their learned shortfall (n).
        u_prev: the previous command (n); ramping: > 0 while recovering from a stop.
        P: the parameters, unpacked; one_period: 1 when the command is held for one period.
    """
    # (omega - w v)/(1 - w) = omega + lead (omega - v), lead = w/(1 - w), on the feed-forward and
    # its own model state; the feedback with its designed lead and share; a longer hold: the servo
    # has settled by its end, no lead
    lead_ff = P["lag_lead"] * (omega_ff - v_ff)
    omega_fb = omega - omega_ff
    wanted = (omega + one_period * (lead_ff + P["fb_lead"] * (omega_fb - v_now + v_ff))
              - P["fb_cut"] * omega_fb - bias)
    step = ca.if_else(ramping > 0, P["ramp_step"], RAMP_OFF)
    ramped = linalg.clamp(wanted, u_prev - step, u_prev + step)
    # the servo heads for u + b from v: its acceleration bounded by accel_limit (module docstring),
    # a servo faster than a period with the lead over its ramp
    reach, heading = accel_reach(P), v_now - bias
    shaped = linalg.clamp(ramped + ramp_lead(ramped - heading, P["ramp_gain"]), heading - reach, heading + reach)
    u = linalg.clamp(shaped, lo, hi)
    # the lag model of the feed-forward's command alone as it was sent (the estimator's model of
    # the whole is v_now): its lead when it had one, less what the acceleration limit held back
    # (the path's own acceleration is what exceeds it), over the hold as the estimator's predictor
    # takes it (one period: the lag's decay; a longer hold: settled at the command)
    u_ff = omega_ff + one_period * lead_ff + (shaped - ramped)
    return Command(u=u, active=(u >= hi) - (u <= lo), v_ff=u_ff + one_period * (v_ff - u_ff) * P["lag_decay"])
