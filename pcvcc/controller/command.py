"""The command shaping: from the velocity the law wants over the period to what the servos get.

* Lagging servos (docs/actuators.md): omega is split into what is known exactly, the path's
  feed-forward omega_ff = K's+, and the feedback on the estimate, omega_fb = omega - omega_ff.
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
    u = linalg.clamp(linalg.clamp(wanted, u_prev - step, u_prev + step), lo, hi)
    # the lag model of the feed-forward's command alone (the estimator's model of the whole is
    # v_now). After a longer hold (no lead applied) this is still about omega_ff: the lead
    # inverts the model, (u_ff - v_ff) decay + u_ff... = omega_ff up to w's share of the average
    u_ff = omega_ff + lead_ff
    return Command(u=u, active=(u >= hi) - (u <= lo), v_ff=u_ff + (v_ff - u_ff) * P["lag_decay"])

