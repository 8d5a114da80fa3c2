"""The monitors and the fault decision: whether the law's command reaches the servos.

* Inputs: a reading or path input that is not finite or beyond INPUT_LIMIT stops the robot for
  that period (FAULT_INPUT), and nothing of it enters the memory.
* Stale: no fresh reading for stale_periods periods stops it (FAULT_STALE).
* Overflow: a law whose results are not finite stops it (FAULT_OVERFLOW); the memory, which only
  the estimator's checked values and the servos' commands enter, stays finite, latches included.
* Tracking lost (tracking solver): the estimate's |r_p - r| above track_lost_m for
  track_lost_periods periods: FAULT_TRACKING, latched.
* Oscillation: a command whose large changes (osc_step) reverse at a rate (smoothed by osc_rate)
  above osc_threshold: a limit cycle or chatter, FAULT_OSCILLATION, latched.
* Innovation: what the estimate hides. Each fresh reading's innovation against the estimate for
  its instant, over the spread the sensors' specs explain (pcvcc.controller.kalman), squared,
  the largest entry smoothed by innov_rate: above innov_threshold the readings disagree with the
  model (slip the estimate trails, a wrong delay, a stuck sensor): FAULT_INNOVATION, latched. For
  the localiser that is the pose against the odometry-propagated one. The spread is widened on
  a commanded change by what servos step_lag_factor times slower than told may still owe of it
  (`step_envelope`: a saturating step is no sensor fault).
* Mismatch: a servo lag the model lacks biases the estimate by theta phi, phi the estimate's
  response to the model's velocity changes (pcvcc.controller.monitor_design). Each servo's scored
  innovation and its regressor phi are smoothed alike (mis_rate); their estimate's share
  (1 - gain_x) beyond the lag and the varying latency the robustness rule guards, above
  mis_bound: the servos are not what the law was told, FAULT_MISMATCH, latched.
A latch only ever sets: a latched stop stays stopped whatever the inputs. The monitors count only
while the law runs (a stop's jump of the commands is no oscillation).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from pcvcc.controller import faults, linalg
from pcvcc.controller.params import BIG


@dataclass(frozen=True)
class Decision:
    """Whether the command runs, the fault code and the monitors' next memory (SX)."""

    run: ca.SX
    fault: ca.SX
    memory: dict


def mismatch(healthy: ca.SX, scored: ca.SX, servo_innov: ca.SX, phi: ca.SX, motion: ca.SX, P: dict,
             M: dict) -> tuple[ca.SX, dict]:
    """Whether the servos' model is flagged wrong now, and the smoothed innovations and regressors.

    The test (pcvcc.controller.monitor_design) is |m| - mis_guard |M_phi| - mis_jitter |motion|
    > mis_bound for any servo: the smoothed innovation beyond what a lag within the guarded
    latency, and a latency varying within it, explain, by more than the sensors' spread over the
    estimate's share 1 - gain_x."""
    rate = (healthy * scored) * P["mis_rate"]   # moves only while the law runs, on a scored reading
    m = M["mis_innov"] + rate * (servo_innov - M["mis_innov"])
    m_phi = M["mis_phi"] + rate * (phi - M["mis_phi"])
    beyond = ca.fabs(m) - P["mis_guard"] * ca.fabs(m_phi) - P["mis_jitter"] * ca.fabs(motion) - P["mis_bound"]
    return ca.mmax(beyond) > 0, dict(mis_innov=m, mis_phi=m_phi)


def step_envelope(u_out: ca.SX, P: dict, M: dict) -> dict:
    """The gap to their commands that servos slower than told may still have, per group (the
    wheels, the joints), after this period's commands u_out: E+ = decay E + max |du|, at most BIG
    (the innovation monitor's allowance, pcvcc.controller.monitor_design)."""
    du = ca.fabs(u_out - M["u_prev"])
    wheels = M["step_wheels"] * P["step_decay_wheels"] + ca.mmax(du[0:2])
    joints = M["step_joints"] * P["step_decay_joints"] + ca.mmax(du[2:])
    return dict(step_wheels=ca.fmin(wheels, BIG), step_joints=ca.fmin(joints, BIG))


def decide(solver: str, *, inputs_ok: ca.SX, law_ok: ca.SX, settled: ca.SX, stale: ca.SX, singular: ca.SX,
           err: ca.SX, u: ca.SX, innov: ca.SX, fresh: ca.SX, periods: ca.SX, est, P: dict, M: dict) -> Decision:
    """The fault decision and the monitors' update (module docstring).

    Args:
        inputs_ok: every input within its limit; law_ok: the law's results finite;
        settled: the estimate has settled; stale: periods since the last fresh reading, after this one;
        singular: KK' near singular; err: the tracking error [m]; u: the shaped command (n), NaN
            where the inputs or the law were not sound (only compared: a NaN compares false);
        innov: the largest squared normalised innovation of this reading; fresh: the reading is fresh;
        periods: how long this command is held; est: the estimator's scored, servo_innov, phi and
        motion (a mapping); P, M: the parameters and memory, unpacked.
    """
    # every flag below is 0 or 1: products and sums are exact, and a compiled comparison costs a
    # Cortex-M4F four instructions where a product costs one
    is_stale = inputs_ok * (stale >= P["stale_periods"])
    healthy = (inputs_ok - is_stale) * law_ok * settled   # inputs_ok (1 - is_stale): is_stale <= inputs_ok
    if solver == "tracking":
        # periods above the threshold while the law runs, back to 0 below it (held while stopped)
        above = err > P["track_lost_m"]
        # (lost + healthy periods) (above >= healthy): lost + periods or 0 while the law runs, lost
        # itself otherwise (the flags 0 or 1: the same numbers as the blend of the two, to the bit)
        lost = (M["lost"] + healthy * periods) * (above >= healthy)
    else:
        lost = M["lost"] * 0   # no end-effector task, no tracking to lose
    du = u - M["u_prev"]
    # per command: one swing out and back is a reversal, a limit cycle reverses again and again.
    # A large change's direction: +1 or -1 where |du| > osc_step, 0 otherwise; osc_dir holds the
    # last large change's, so a reversal is a large change against it (every value a small whole
    # number: exact)
    large = (du > P["osc_step"]) - (du < -P["osc_step"])
    reversal = large * M["osc_dir"] < 0
    # a score moves only while the law runs (rate 0 otherwise: the score stays exactly)
    osc = M["osc"] + (healthy * P["osc_rate"]) * (reversal - M["osc"])
    # sign(2 large + dir) is the new direction where the law runs and the change is large, the
    # last one otherwise (|2 large| = 2 outweighs |dir| <= 1)
    osc_dir = ca.sign((2 * healthy) * large + M["osc_dir"])
    score = M["innov"] + (healthy * fresh * P["innov_rate"]) * (innov - M["innov"])
    lost_latched = linalg.any_of([M["lost_latched"], healthy * (lost >= P["track_lost_periods"])])
    osc_latched = linalg.any_of([M["osc_latched"], healthy * (ca.mmax(osc) > P["osc_threshold"])])
    innov_latched = linalg.any_of([M["innov_latched"], healthy * (score > P["innov_threshold"])])
    wrong, mis_memory = mismatch(healthy, est["scored"], est["servo_innov"], est["phi"], est["motion"], P, M)
    mis_latched = linalg.any_of([M["mis_latched"], healthy * wrong])
    # the latches' bits, summed once: the fault code's part and (0 when none is set) the run test
    latched = (faults.FAULT_TRACKING * lost_latched + faults.FAULT_OSCILLATION * osc_latched
               + faults.FAULT_INNOVATION * innov_latched + faults.FAULT_MISMATCH * mis_latched)
    run = healthy * (latched == 0)
    # FAULT_INPUT (1 - inputs_ok) + inputs_ok (FAULT_SINGULAR singular + FAULT_OVERFLOW (1 - law_ok)),
    # gathered on inputs_ok (small whole numbers: exact)
    sound = (faults.FAULT_SINGULAR * singular + (faults.FAULT_OVERFLOW - faults.FAULT_INPUT)
             - faults.FAULT_OVERFLOW * law_ok)
    fault = faults.FAULT_INPUT + inputs_ok * sound + faults.FAULT_STALE * is_stale + latched
    memory = dict(lost=lost, osc=osc, osc_dir=osc_dir, innov=score, lost_latched=lost_latched,
                  osc_latched=osc_latched, innov_latched=innov_latched, mis_latched=mis_latched, **mis_memory)
    return Decision(run=run, fault=fault, memory=memory)
