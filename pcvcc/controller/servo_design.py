"""The feedback's lead and share on a lagging servo, designed from the lag, the delay and the
sensors' noise (docs/actuators.md, "The feedback's design").

The command splits the law's omega into the feed-forward (the path's part, known exactly: it goes
through the inverse of the lag model, pcvcc.controller.command) and the feedback on the estimate,
which carries the sensors' noise. The feedback's command is

    u_fb = (1 + fb_lead - fb_cut) omega_fb - fb_lead v_fb

and the pair (fb_lead, fb_cut) is chosen per servo group (the wheels, which move the pose too; the
joints) on the scalar sampled loop of pcvcc.controller.robust_gain: integrator, first-order lag as
a state, the reading D periods old, the Kalman estimator with the group's gain in the loop, the
implicit feedback share c over COVERED_C. The rule:

* exact readings keep the full lead (fb_lead = lead, fb_cut = 0: the former law, which tracks a
  told lag to the ideal figure); noisy readings take the lead off the feedback (fb_lead = 0): the
  lead, about tau/h, multiplies the estimate's noise, and when the robot first moves after its
  settling readings the recovery ramp (a rate limit) cuts the lead's catch-up command, which then
  rings into the oscillation monitor (measured: lag 10 ms + 16-bit encoders, stopped with the
  lead, 3.6e-5 m without; the linear loop does not see the rate limit);
* every noisy candidate must keep the noise its feedback puts on the command,
  (1 + fb_lead - fb_cut) sigma_x / h (sigma_x the estimate's noise, from the robot's noisiest
  reading and its Kalman gain), within FB_NOISE_MAX; when no lead fails the margin, a part of
  the lead comes back, the smallest share that meets it: a little lead damps the lag's ringing
  that the cut would otherwise have to take out (20-bit encoders at lag 50 ms: 3.2e-5 m cut to a
  quarter, 3.5e-6 m with a tenth of the lead; lag 5 ms + a 1e-5 localiser: 9.0e-5 m cut to half,
  8.9e-6 m with a quarter of the lead); a reading too noisy for the whole share gets it cut
  (12-bit encoders at lag 5 ms: 1.50e-3 m and chatter 0.0104 uncut, 1.13e-3 m and 0.0021 at
  half); none quiet enough within the margin: the quietest one without a lead that meets it;
* of those candidates, in order, the first whose loops all stay within the margin: the nominal
  loop and the ones the robustness rule guards (a reading latency_margin periods later, servos
  lag_margin times as slow or as fast) settle within SETTLE_S (spectral radius <= radius_limit);
  a feedback share is cut (fb_cut) only when no fuller one meets it (the cut loses the feedback's
  rejection of what the scalar model leaves out);
* none within the margin: the group is refused (ServoRefused, naming the servos and the figures).

The design also reports the loop's steady-state error variance under the reading's noise (var r)
and the servo's speed error (var q per period), X_00 of the discrete Lyapunov equation
X = A X A' + B diag(r, q) B' (docs/actuators.md's table). No lag: (0, 0), the paper's law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pcvcc.controller.robust_gain import COVERED_C, loop_matrices
from pcvcc.errors import PcvccError

# (share of the full lead, fb_cut), in the order the rule tries them (module docstring)
NOISY_CANDIDATES = tuple((share, 0.0) for share in (0.0, 0.1, 0.25, 0.5, 1.0)) + tuple((0.0, cut) for cut in (0.5, 0.75, 0.9))
# exact readings: the full lead, unless a guarded loop is unstable with it (a delay and a long lag)
EXACT_CANDIDATES = ((1.0, 0.0),) + NOISY_CANDIDATES
SETTLE_S = 1.0           # [s]: a guarded loop must settle (by 1/e) within this long
# [rad/s]: the most noise (std) a noisy feedback may put on the command, (1 + fb_lead - fb_cut)
# sigma_x / h: half the chatter (0.01) a run is held to, because sigma_x (white noise through a
# scalar filter) underestimates the chatter up to about twice (docs/actuators.md: 12-bit encoders
# at lag 5 ms, 0.0058 predicted, 0.0104 measured; a 1e-3 localiser at lag 5 ms with a quarter of
# the lead, 0.011 predicted, stopped by the oscillation monitor)
FB_NOISE_MAX = 0.005
_DOUBLINGS = 60        # Smith's doubling: the series sum A^k Q A'^k to A^(2^60)
# [rad/s]: the most noise the joints' full lead may put on the command while the robot makes its
# first move after the settling readings (the recovery ramp), (1 + lag_lead) sigma_first / h with
# sigma_first the estimate's per-period correction then (first_move_lead). Measured, not derived
# (docs/actuators.md, "The first move"): every campaign row up to it gains or stays within 12 %
# (14-bit encoders at lag 5 ms, 0.016, 1.71e-4 -> 1.72e-4 m); past it the lead helps some rows and
# hurts others (12-bit encoders at 5 ms, 0.064: 9.6e-4 -> 1.03e-3 m; a 1e-4 localiser at 20 ms, 0.054:
# 1.14e-4 -> 8.4e-5 m); without the bound on the lead's part (pcvcc.controller.command) 12-bit at
# 5 ms stopped with the oscillation fault two periods into the move
FIRST_MOVE_NOISE_MAX = 0.02


def radius_limit(gain: float, h: float) -> float:
    """The largest spectral radius a guarded loop may have: exp(-h / SETTLE_S), or, when the
    estimator's own decay 1 - gain is slower, half its rate (a reading trusted that little is
    corrected that slowly whatever the feedback does; the guarded loops sit on that mode)."""
    return max(math.exp(-h / SETTLE_S), 1.0 - gain / 2)


class ServoRefused(PcvccError):
    """A servo group whose lag, delay and noise no feedback of the design can stabilise."""


@dataclass(frozen=True)
class GroupDesign:
    """One servo group's design and its figures.

    Attributes:
        fb_lead, fb_cut: the command's factors for the group's servos.
        radius: the largest spectral radius of the guarded loops with them.
        variance: the nominal loop's steady-state error variance over the reading's [1].
    """

    fb_lead: float
    fb_cut: float
    radius: float
    variance: float


def lyapunov(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """X = A X A' + Q of a stable A, by doubling (products only: the same on every machine)."""
    x, ak = q.copy(), a.copy()
    for _ in range(_DOUBLINGS):
        x = x + ak @ x @ ak.T
        ak = ak @ ak
        if not np.any(np.abs(ak) > 1e-300):
            break
    return x


def _variance(gain: float, delay: int, tau: float, lead: float, cut: float, r: float, q: float) -> float:
    """The worst steady-state error variance over COVERED_C of the nominal loop, in units of r + q."""
    worst = 0.0
    for c in COVERED_C:
        a, b = loop_matrices(c, gain, delay, delay, tau, tau, fb_lead=lead, fb_cut=cut)
        x = lyapunov(a, b @ np.diag([r, q]) @ b.T)
        worst = max(worst, float(x[0, 0]) / max(r + q, 1e-300))
    return worst


def _radius(gain: float, delay: int, tau: float, lead: float, cut: float, latency_margin: int,
            lag_margin: float) -> float:
    """The largest spectral radius of the nominal and the guarded loops over COVERED_C."""
    loops = [(delay, tau)]
    if latency_margin > 0:
        loops.append((delay + latency_margin, tau))
    if lag_margin > 1.0:
        loops += [(delay, lag_margin * tau), (delay, tau / lag_margin)]
    out = 0.0
    for c in COVERED_C:
        for d_true, tau_true in loops:
            a, _ = loop_matrices(c, gain, delay, d_true, tau_true, tau, fb_lead=lead, fb_cut=cut)
            out = max(out, float(max(abs(np.linalg.eigvals(a)))))
    return out


def design_group(lag_lead: float, tau: float, gain: float, delay: int, r: float, q: float, *, noisy: bool, h: float,
                 latency_margin: int = 1, lag_margin: float = 2.0, sigma_x: float = 0.0) -> GroupDesign | None:
    """The group's (fb_lead, fb_cut) (module docstring), None when no candidate meets the margin.

    Args:
        lag_lead: the group's full lead (the feed-forward's); tau: its lag [periods].
        gain: the estimator's position gain; delay: the reading's age told [periods].
        r, q: the group's reading's variance and the speed error's per period (same units).
        noisy: any reading of the robot is noisy (then no lead on the feedback).
        h: the control period [s] (the margin, radius_limit).
        sigma_x: the std of the estimate's noise the feedback carries (the robot's noisiest
            reading through its Kalman gain); a noisy candidate is admitted only while
            (1 + fb_lead - fb_cut) sigma_x / h <= FB_NOISE_MAX (module docstring).
    """
    if tau <= 0:
        return GroupDesign(0.0, 0.0, 0.0, 0.0)
    if not noisy:
        return _first_within_margin(EXACT_CANDIDATES, lag_lead, tau, gain, delay, r, q, h, latency_margin, lag_margin)
    quiet = tuple((share, cut) for share, cut in NOISY_CANDIDATES
                  if (1 + share * lag_lead - cut) * sigma_x / h <= FB_NOISE_MAX)
    # none quiet enough within the margin: the quietest feedback without a lead that meets it
    return (_first_within_margin(quiet, lag_lead, tau, gain, delay, r, q, h, latency_margin, lag_margin)
            or _first_within_margin(tuple(sorted(c for c in NOISY_CANDIDATES if c[0] == 0.0)[::-1]), lag_lead,
                                    tau, gain, delay, r, q, h, latency_margin, lag_margin))


def _first_within_margin(candidates: tuple, lag_lead: float, tau: float, gain: float, delay: int, r: float, q: float,
                         h: float, latency_margin: int, lag_margin: float) -> GroupDesign | None:
    """The first (share of the lead, fb_cut) of `candidates` whose loops all meet the margin."""
    for share, cut in candidates:
        lead = share * lag_lead
        radius = _radius(gain, delay, tau, lead, cut, latency_margin, lag_margin)
        if radius <= radius_limit(gain, h):
            return GroupDesign(lead, cut, radius, _variance(gain, delay, tau, lead, cut, r, q))
    return None


def first_move_lead(lag_lead: float, fb_lead: float, sigma_first: float, h: float) -> float:
    """The joints' feedback lead while the robot makes its first move after the settling readings
    (and recovers after a stop), the recovery ramp on (docs/actuators.md, "The first move").

    The first move corrects the start error (the settling readings' average against the path), a
    step much larger than the estimate's noise: the full lead makes the lagging servos deliver it
    within the ramp. The command ramps the velocity the servos should reach and inverts the lag
    after the ramp (pcvcc.controller.command), so the lead never pulls against the ramp. The lead
    multiplies the estimate's corrections of that time, sigma_first per period (the running mean's
    gain 1/settle_readings times the noisiest reading), so it is given only while
    (1 + lag_lead) sigma_first / h <= FIRST_MOVE_NOISE_MAX; otherwise the feedback keeps fb_lead.
    Exact readings (sigma_first = 0) keep their lead, which the design already gives in full."""
    if lag_lead <= 0 or (1 + lag_lead) * sigma_first / h > FIRST_MOVE_NOISE_MAX:
        return fb_lead
    return max(lag_lead, fb_lead)
