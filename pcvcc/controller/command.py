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
  command leads the ramp by the shortfall of the feed-forward's own change per period,
  x = y + x_ff|x_ff|/(2 a h), x_ff = omega_ff - v_ff (ramp_lead; p's ramp_gain = 1/(2 a h), 0 for
  lagging servos and where no limit is told): where the path accelerates steadily the servo's
  change per period is x_ff, so the lead is the ramp's exact shortfall there, and it is a known
  quantity, not a function of y: the velocity's recursion is not amplified (a lead on y is the
  ramp's inverse, whose slope 1/(1 - |x|/(a h)) multiplies the servo's velocity error by 1 - 8 = -7
  a period at 0.875 of the reach) and the feedback's noise is not squared into it. The feed-forward's
  lag model sees what the limit held back, except for such a servo (p's ff_holdback 0): its x_ff
  is then the path's change alone (a holdback in it would wind the lead up against the limit). The box [lo, hi]
  (velocity bounds, joint limits) has the last word.
* Recovery: after a stop (a stale reading, a non-finite input, the estimate settling) the velocity
  the servos should reach ramps back from where their lag model has them by at most ramp_step per
  period, for as many periods as the widest command needs to cross its box, instead of jumping to
  the law's catch-up command: a stop alone never looks like an oscillation. The lead inverts the
  lag after the ramp (anti-windup: the servo's velocity ramps, the command of a lagging servo may
  step by more), and while it ramps the feedback's lead grows by first_lead to its first move's
  (pcvcc.controller.servo_design.first_move_lead; docs/actuators.md, "The first move"). Without
  lag (v = u_prev + b) this is the ramp on the command from the previous one.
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


def ramp_lead(x_ff: ca.SX, gain: ca.SX) -> ca.SX:
    """How far a servo faster than a period is commanded past the velocity change the law wants
    over the period: the ramp's shortfall gain x_ff|x_ff| of the feed-forward's change x_ff
    (gain = 1/(2 accel_limit h); module docstring). Its ramp's displacement is x - gain x|x| for a
    change x; where the path accelerates steadily x = x_ff every period, and x = y + gain x_ff|x_ff|
    makes y's displacement exactly, with the servo's velocity recursion left as it is (a lead on
    the law's whole y, gain y|y| or the exact root, amplifies it: ok-straight 7.65e-7 and 9.4e-7 m
    against 5.59e-7 m: docs/actuators.md). 0 to the bit where gain is 0 (no limit told, or a lag)."""
    return gain * x_ff * ca.fabs(x_ff)


def shape(omega: ca.SX, omega_ff: ca.SX, lo: ca.SX, hi: ca.SX, v_now: ca.SX, v_ff: ca.SX, bias: ca.SX,
          ramping: ca.SX, P: dict, one_period: ca.SX) -> Command:
    """The command for the law's omega (module docstring).

    Args:
        omega, lo, hi: the law's velocity and its box (n) [rad/s]; omega_ff: its feed-forward part (n).
        v_now: the servos' velocities now by the lag model (n); v_ff: the feed-forward's share of
            them (n); bias: their learned shortfall (n).
        ramping: > 0 while recovering from a stop (the first move after the settling readings too).
        P: the parameters, unpacked; one_period: 1 when the command is held for one period.
    """
    # (omega - w v)/(1 - w) = omega + lead (omega - v), lead = w/(1 - w), on the feed-forward and
    # its own model state; the feedback with its designed lead and share; a longer hold: the servo
    # has settled by its end, no lead
    # the recovery ramp (anti-windup): the velocity the servos should reach moves by at most
    # ramp_step a period from where their lag model has them, and the lead inverts the lag after
    # the ramp, so that it never pulls against it (the command may step by more, the servo does
    # not); while it ramps the feedback takes its first move's lead (servo_design.first_move_lead)
    ramp = ramping > 0
    step = ca.if_else(ramp, P["ramp_step"], RAMP_OFF)
    omega = linalg.clamp(omega, v_now - step, v_now + step)
    lead_ff = P["lag_lead"] * (omega_ff - v_ff)
    omega_fb = omega - omega_ff
    fb_lead = P["fb_lead"] + ramp * P["first_lead"]   # (0/1 times: exact; cheaper than a select)
    lead_fb = linalg.clamp(fb_lead * (omega_fb - v_now + v_ff), -step, step)
    ramped = omega + one_period * (lead_ff + lead_fb) - P["fb_cut"] * omega_fb - bias
    # the servo heads for u + b from v: its acceleration bounded by accel_limit (module docstring),
    # a servo faster than a period with the lead over its ramp
    reach, heading = accel_reach(P), v_now - bias
    shaped = linalg.clamp(ramped + ramp_lead(omega_ff - v_ff, P["ramp_gain"]), heading - reach, heading + reach)
    u = linalg.clamp(shaped, lo, hi)
    # the lag model of the feed-forward's command alone as it was sent (the estimator's model of
    # the whole is v_now): its lead when it had one, less what the acceleration limit held back
    # (the path's own acceleration is what exceeds it), over the hold as the estimator's predictor
    # takes it (one period: the lag's decay; a longer hold: settled at the command). A servo led
    # over its ramp keeps the path's change alone: the limit also holds back the feedback's noise
    # (16-bit encoders: 5e-3 rad/s against a reach of 2e-3), which would wind its lead up
    u_ff = omega_ff + one_period * lead_ff + (shaped - ramped) * P["ff_holdback"]
    return Command(u=u, active=(u >= hi) - (u <= lo), v_ff=u_ff + one_period * (v_ff - u_ff) * P["lag_decay"])
