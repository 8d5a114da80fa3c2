"""The command shaping: from the velocity the law wants over the period to what the servos get.

* Lagging servos (README, "Commands for lagging servos"): the servo starts the period at the lag
  model's v, so it is commanded u = (omega - w v)/(1 - w) (pcvcc.controller.params explains w).
* Sag: the estimator learns each servo's rate shortfall b (pcvcc.controller.estimator); the
  command adds it back, u - b (integral action through the estimator's bias; its stability rule
  is the Kalman filter's, README "Cancelling the servos' sag"), bounded by bias_max so that a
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
    """

    u: ca.SX
    active: ca.SX


def shape(omega: ca.SX, lo: ca.SX, hi: ca.SX, v_now: ca.SX, bias: ca.SX, u_prev: ca.SX, ramping: ca.SX,
          P: dict, one_period: ca.SX) -> Command:
    """The command for the law's omega (module docstring).

    Args:
        omega, lo, hi: the law's velocity and its box (n) [rad/s].
        v_now: the servos' velocities now by the lag model (n); bias: their learned shortfall (n).
        u_prev: the previous command (n); ramping: > 0 while recovering from a stop.
        P: the parameters, unpacked; one_period: 1 when the command is held for one period.
    """
    # (omega - w v)/(1 - w) = omega + lead (omega - v), lead = w/(1 - w); a longer hold: the servo
    # has settled by its end, no lead
    wanted = omega + P["lag_lead"] * (one_period * (omega - v_now)) - bias
    step = ca.if_else(ramping > 0, P["ramp_step"], RAMP_OFF)
    u = linalg.clamp(linalg.clamp(wanted, u_prev - step, u_prev + step), lo, hi)
    return Command(u=u, active=(u >= hi) - (u <= lo))

