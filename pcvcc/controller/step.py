"""The controller step at a fixed period h: the DNN of Eq. 27 (or 37) sampled for firmware, with
the estimator, lag model and monitors a real robot's plant needs around it.

The law. Both linear parts are discretised backward-Euler (implicitly), sharing nothing with
forward Euler's stability limit h zeta eig(KK') < 2, which the paper's gains break by a factor of
5 to 70 at 1 kHz:

    s+    = (I + h sigma KK')^-1 (s + h sigma r_p')            backward Euler of Eq. 26's s'
    fb    = zeta K' (I + h zeta KK')^-1 e_pred                e+ = (I + h zeta KK')^-1 e
    omega = P(fb + K' s+ + kappa)                             Eq. 27

with e_pred = (r_p - r) + h (r_p' - KK' s+), the error predicted for the end of the hold given
the compensation's known deficit. At the equilibrium of Eq. 27 (r = r_p, KK's = r_p') fb = 0
and s+ = s exactly; as h -> 0 every term tends to Eq. 27's. The criterion's rates get the same
treatment (criterion_gains). The period is h times the input `hold`: a command that will be held
for k periods (an FMU's long communication step) is designed for k h.

Around the law (the paper has a perfect plant; a robot's measurement is late, its servos lag and
its sensors are noisy), the step keeps an estimate of the configuration (pcvcc.controller.memory):
- The estimate is the model's prediction: each period it advances by what the servos did with the
  step's own commands (a first-order lag model, v' = (u - v)/tau), so a measurement that arrives
  `ctl_delay` periods late, or not at all for a while (the same `seq`), is pushed forward to now.
- A fresh measurement (its `seq` changed) corrects the estimate by gain G times its innovation
  against the estimate of the period it was taken in; the whole history shifts with it, so the
  correction is counted once (G = 1, no delay: the estimate is the measurement, the paper's law).
  A gain below 1 filters noise from the commands and keeps the loop stable when the plant is a
  period slower than told (pcvcc.controller.robust_gain's rule picks it).
- The law's omega is the velocity wanted over the period; with a lag, the command is chosen so
  that the servo, from where the model says it is, gets there: halfway between hitting omega as
  the period's average and as its end velocity (controller_values in pcvcc.controller.params).

Faults (the paper is silent on them; a wheelchair with arms must not turn a bad reading into a
lurch):
- an input that is not finite: omega = 0, s kept, FAULT_INPUT;
- no fresh measurement for `stale_periods` periods: omega = 0, s kept, FAULT_STALE;
- parameters that make no sense (bounds not around 0, negative gains): omega = 0, FAULT_PARAM;
- KK' with an eigenvalue below `kkt_floor`: K^+ is damped (KK' + floor I), FAULT_SINGULAR, the
  robot keeps moving;
- a computation that overflows anyway (inputs near 1e300): omega = 0, s kept, FAULT_OVERFLOW;
- tracking lost: the error above `track_lost_m` for `track_lost_periods` (tracking solver):
  FAULT_TRACKING, latched: the robot stays stopped;
- oscillation: a command whose large changes (`osc_step`) reverse at a rate (smoothed by
  `osc_rate`) above `osc_threshold`: a limit cycle or chatter, FAULT_OSCILLATION, latched.
Joint velocities are cut so that no joint passes its URDF limit within the period, and omega
never leaves [omega_min, omega_max].
"""

from __future__ import annotations

import casadi as ca

from pcvcc.controller import criterion, linalg
from pcvcc.controller.dnn import law_symbols
from pcvcc.controller.memory import READINGS_CAP, memory_layout
from pcvcc.controller.params import ParamLayout
from pcvcc.tasks.world import CASADI, arc_pose

STEP_INPUTS = ["t", "q", "s", "r_p", "dr_p", "p", "seq", "hold", "mem"]
STEP_OUTPUTS = ["omega", "s_next", "mem_next", "fault", "track_err", "active", "r", "s_l"]

# fault bits of the `fault` output
FAULT_INPUT = 1         # an input was NaN or infinite: stopped
FAULT_SINGULAR = 2      # KK' near singular: damped solve, still moving
FAULT_STALE = 4         # the measurement did not advance for stale_periods periods: stopped
FAULT_PARAM = 8         # the parameter vector is inconsistent: stopped
FAULT_OVERFLOW = 16     # finite inputs so large that the step overflowed: stopped
FAULT_TRACKING = 32     # tracking lost: stopped, latched
FAULT_OSCILLATION = 64  # a limit cycle or chatter: stopped, latched
FAULT_BITS = {"input": FAULT_INPUT, "singular": FAULT_SINGULAR, "stale": FAULT_STALE,
              "param": FAULT_PARAM, "overflow": FAULT_OVERFLOW, "tracking": FAULT_TRACKING,
              "oscillation": FAULT_OSCILLATION}
# each fault in words, for messages (generated into the config header for the C runtime)
FAULT_WORDS = {"input": "non-finite input", "singular": "K near singular", "stale": "stale sensor",
               "param": "bad parameters", "overflow": "overflow", "tracking": "tracking lost",
               "oscillation": "oscillation"}
STOPPING_FAULTS = (FAULT_INPUT | FAULT_STALE | FAULT_PARAM | FAULT_OVERFLOW | FAULT_TRACKING
                   | FAULT_OSCILLATION)
MONITOR_FAULTS = FAULT_TRACKING | FAULT_OSCILLATION  # latched: a run that ends in one failed

_DBL_MAX = 1.7976931348623157e308


def _finite(x: ca.SX) -> ca.SX:
    """1 where x is finite, 0 for NaN or +-inf: |x| <= DBL_MAX is false for both (NaN compares
    false). A clamp is no check: C's fmin/fmax return the other operand when one is NaN."""
    return ca.fabs(x) <= _DBL_MAX


def _all_finite(*parts: ca.SX) -> ca.SX:
    """1 when every entry of every part is finite. One sum serves them all: NaN or inf anywhere
    makes it non-finite (two huge entries overflowing it only err on the safe side)."""
    return _finite(sum(ca.sum1(ca.vec(x)) for x in parts))


def _all(conditions: list) -> ca.SX:
    out = conditions[0]
    for c in conditions[1:]:
        out = ca.logic_and(out, c)
    return out


def _any(conditions: list) -> ca.SX:
    out = conditions[0]
    for c in conditions[1:]:
        out = ca.logic_or(out, c)
    return out


def _params_consistent(P: dict[str, ca.SX], max_delay: int) -> ca.SX:
    lo, hi = P["omega_min"], P["omega_max"]
    ok = [ca.logic_and(lo[i] <= 0, hi[i] >= 0) for i in range(lo.shape[0])]
    ok += [P[k] >= 0 for k in ("zeta", "sigma", "alpha", "lambda1", "lambda2", "lambda3")]
    ok += [P["kkt_floor"] > 0, P["stale_periods"] >= 1]
    ok += [P["theta_min"][i] <= P["theta_max"][i] for i in range(P["theta_min"].shape[0])]
    # what the law is told: a delay the history covers, gains in (0, 1] (the lag factors come from
    # the config; one that makes the command's division blow up is an overflow fault)
    ok += [_any([P["ctl_delay"] == d for d in range(max_delay + 1)])]
    ok += [ca.logic_and(P[k] > 0, P[k] <= 1) for k in ("gain_pose", "gain_wheels", "gain_joints")]
    ok += [P["track_lost_m"] > 0, P["track_lost_periods"] >= 1, P["osc_step"] > 0,
           ca.logic_and(P["osc_rate"] > 0, P["osc_rate"] <= 1), P["osc_threshold"] > 0]
    return _all(ok)


def _velocity_bounds(q: ca.SX, P: dict[str, ca.SX], m: int, h: ca.SX) -> tuple[ca.SX, ca.SX]:
    """omega's box this period: the configured bounds, with the joints' cut so that theta + h omega
    stays inside [theta_min, theta_max] (the paper bounds only velocities). Both ends are clamped
    into the configured box, so lo <= hi and omega never leaves it, even from outside a limit."""
    lo, hi = P["omega_min"], P["omega_max"]
    theta = q[5:5 + 2 * m]
    j_lo = linalg.clamp((P["theta_min"] - theta) / h, lo[2:], hi[2:])
    j_hi = linalg.clamp((P["theta_max"] - theta) / h, lo[2:], hi[2:])
    return ca.vertcat(lo[0:2], j_lo), ca.vertcat(hi[0:2], j_hi)


def _near_singular(A: ca.SX, floor: ca.SX) -> ca.SX:
    """1 when KK' has an eigenvalue below `floor`, exactly: A - floor I is then not positive
    definite, which its LDL' factorisation shows as a pivot that is not > 0 (a NaN pivot after a
    zero one counts too, since NaN > 0 is false)."""
    _, d = linalg.ldl(A - floor * ca.SX.eye(A.shape[0]))
    return _any([ca.logic_not(dj > 0) for dj in d])


def _estimate(q_meas: ca.SX, fresh: ca.SX, P: dict[str, ca.SX], M: dict[str, ca.SX], m: int,
              max_delay: int) -> tuple[ca.SX, list[ca.SX]]:
    """The configuration now, and the history shifted by the same correction (module docstring).

    The correction is written g q_meas + (1 - g) q_prior + g (q_prior - q_then), which is
    q_prior + g (q_meas - q_then) but, with g = 1 and no delay, exactly q_meas: the paper's law
    on an exact plant is unchanged to the bit. For a fresh measurement g = max(G, 1/n) at the n-th
    one (the running mean until the gain G takes over, as a Kalman gain from an unknown start
    does; the memory is zeros before the first, so the whole history becomes it), 0 for a held one.
    """
    nq = 5 + 2 * m
    n = M["readings"] + 1
    g3 = [ca.if_else(fresh, ca.fmax(P[k], 1 / n), 0) for k in ("gain_pose", "gain_wheels", "gain_joints")]
    g = ca.vertcat(*[g3[0]] * 3, *[g3[1]] * 2, *[g3[2]] * (2 * m))
    prior = M["q_est"]
    hist = [M["q_hist"][j * nq:(j + 1) * nq] for j in range(max_delay)]
    # the estimate of the period the measurement was taken in
    then = sum((ca.if_else(P["ctl_delay"] == d, x, 0) for d, x in enumerate([prior] + hist)), ca.SX.zeros(nq))
    q_now = g * q_meas + (1 - g) * prior + g * (prior - then)
    shift = q_now - prior
    return q_now, [past + shift for past in hist]


def _advance(q: ca.SX, u: ca.SX, v: ca.SX, P: dict[str, ca.SX], platform, h: ca.SX,
             one_period: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The model's configuration and servo velocities one hold later, given the command u.

    Over one period the servo's velocity is u + (v - u) e^(-t/tau), so the displacement is
    u h + (v - u) lag_avg h; a longer hold is taken as settled (the lag is a few periods at most).
    The platform moves along the arc of its wheels' displacements (exact for constant rates).
    """
    avg = ca.if_else(one_period, P["lag_avg"], 0)
    decay = ca.if_else(one_period, P["lag_decay"], 0)
    disp = u * h + (v - u) * avg * h
    v_next = u + (v - u) * decay
    return ca.vertcat(arc_pose(q, disp[0], disp[1], platform, CASADI), q[3:] + disp), v_next


def controller_step(model, layout: ParamLayout, h: float, solver: str = "tracking",
                    name: str | None = None, *, max_delay: int = 2) -> ca.Function:
    """The sampled law as a Function of (t, q, s, r_p, dr_p, p, seq, hold, mem).

    Args:
        model: the robot's RobotModel.
        layout: the parameter vector's layout.
        h: control period [s].
        solver: "tracking" (Eq. 27) or "adjust" (Eq. 37, no end-effector task).
        name: the Function's name (default "step_<solver>").
        max_delay: the longest delay [periods] the step can be told (its history's length).

    Inputs: t [s]; q (5+2m) measured configuration; s (6) solver state; r_p (6) [m], dr_p (6)
    [m/s] desired path; p the parameter vector (ParamLayout); seq the measurement's sequence
    counter (it must change whenever q is fresh); hold the periods this command will be held
    (1 but for an FMU's long communication step); mem the step's memory
    (pcvcc.controller.memory), zeros at start.

    Outputs: omega (2+2m) [rad/s], the servos' commands; s_next (6); mem_next; fault (FAULT_*
    bits, 0 when healthy); track_err = norm(r_p - r) [m] of the estimate; active (2+2m): +1 where
    omega sits on its upper bound, -1 on its lower, 0 inside; r (6) and s_l (3) [m] of the estimate.
    """
    if h <= 0:
        raise ValueError(f"control period must be > 0, got {h}")
    if solver not in ("tracking", "adjust"):
        raise ValueError(f"unknown solver {solver!r} (allowed: tracking, adjust)")
    m = model.m
    memory = memory_layout(m, max_delay)
    t, q_meas, s, r_p, dr_p, p = law_symbols(model, layout)
    seq = ca.SX.sym("seq")
    hold = ca.SX.sym("hold")
    mem = ca.SX.sym("mem", memory.size)
    P = layout.unpack(p)
    M = memory.unpack(mem)

    # --- the measurement: fresh or held, and the configuration now -----------------------------
    # (a non-finite input stops the robot this period; it must not enter the memory: the model's
    # quantities below only ever see finite values, and a corrupt memory starts afresh)
    inputs_ok = _all_finite(t, q_meas, s, r_p, dr_p, p)
    mem_ok = _all_finite(mem)
    seq_ok = _finite(seq)
    hold_ok = ca.logic_and(_finite(hold), hold >= 1)
    periods = ca.if_else(hold_ok, hold, 1)   # how long this command will be held [periods]
    h_eff = periods * h
    fresh = _all([inputs_ok, seq_ok, seq != M["last_seq"]])
    age_next = ca.if_else(fresh, 0, M["age"] + periods)
    q_now, hist = _estimate(ca.if_else(inputs_ok, q_meas, 0), fresh, P, M, m, max_delay)

    # --- the law at the estimate ---------------------------------------------------------------
    r, K, s_l, C2 = model.kinematics(q_now)
    A = linalg.gram(K)
    eye = ca.SX.eye(6)
    singular = _near_singular(A, P["kkt_floor"])
    I = criterion.criterion_vector(t, q_now, s_l, P, m, h_eff)
    L = criterion.least_squares_L(C2, P["b"], I)
    e = r_p - r
    hs = h_eff * P["sigma"]
    if solver == "tracking":
        s_new = linalg.spd_solve(eye + hs * A, s + hs * dr_p)
        # r_p' - KK's+ is (s+ - s) / (h sigma) by the line above: the compensation's deficit
        e_pred = e + (s_new - s) / P["sigma"]
        # one K' product for all three terms: fb + K's+ + kappa = K'(...) + alpha L (Eq. 21, 27)
        damped = A + ca.if_else(singular, P["kkt_floor"], 0) * eye
        inner = (P["zeta"] * linalg.spd_solve(eye + h_eff * P["zeta"] * A, e_pred) + s_new
                 - P["alpha"] * linalg.spd_solve(damped, K @ L))
        u_law = K.T @ inner + P["alpha"] * L
    else:
        s_new = linalg.spd_solve(eye + hs * A, s)
        u_law = K.T @ s_new + P["alpha"] * L
    lo, hi = _velocity_bounds(q_now, P, m, h_eff)
    omega_law = linalg.clamp(u_law, lo, hi)   # the velocity wanted over the period
    # the command for a lagging servo that starts the period at v_est: u = (omega - w v_est)/(1 - w)
    # (pcvcc.controller.params.controller_values explains the weight w)
    one_period = periods == 1
    weight = ca.if_else(one_period, P["lag_weight"], 0)
    u_cmd = (omega_law - weight * M["v_est"]) / (1 - weight)
    omega_new = linalg.clamp(u_cmd, lo, hi)

    # --- faults: decide, then select outputs so that nothing non-finite leaves the step -------
    params_ok = ca.logic_and(inputs_ok, _params_consistent(P, max_delay))
    computed_ok = _all_finite(u_law, u_cmd, s_new)   # before the clamps: a clamp would hide a NaN
    in_bad = ca.logic_not(_all([inputs_ok, mem_ok, seq_ok, hold_ok]))
    is_stale = ca.logic_and(inputs_ok, age_next >= P["stale_periods"])
    # the estimate has settled once the running mean has reached the smallest gain: until then the
    # robot holds still (a noisy first reading must not be chased; with G = 1 it never waits)
    readings = ca.fmin(M["readings"] + fresh, READINGS_CAP)
    g_min = ca.fmin(ca.fmin(P["gain_pose"], P["gain_wheels"]), P["gain_joints"])
    settled = readings * g_min >= 1
    healthy = _all([ca.logic_not(in_bad), ca.logic_not(is_stale), params_ok, computed_ok, settled])
    err = ca.norm_2(e)
    err = ca.if_else(_finite(err), err, 0)
    # monitors, updated only while the law runs (a stop's jump of the commands is no oscillation)
    if solver == "tracking":
        lost_next = ca.if_else(healthy, ca.if_else(err > P["track_lost_m"], M["lost"] + periods, 0), M["lost"])
    else:
        lost_next = M["lost"] * 0   # no end-effector task, no tracking to lose
    du = omega_new - M["u_prev"]
    big = ca.fabs(du) > P["osc_step"]
    # per command: one swing out and back is a reversal, a limit cycle reverses again and again
    reversal = ca.logic_and(big, du * M["du_last"] < 0)
    osc_next = ca.if_else(healthy, M["osc"] + P["osc_rate"] * (reversal - M["osc"]), M["osc"])
    du_last_next = ca.if_else(ca.logic_and(healthy, big), du, M["du_last"])
    # a monitor trips only while the law runs (its thresholds are parameters, checked by then)
    lost_latched = ca.logic_or(M["lost_latched"] > 0,
                               ca.logic_and(healthy, lost_next >= P["track_lost_periods"]))
    osc_latched = ca.logic_or(M["osc_latched"] > 0, ca.logic_and(
        healthy, _any([osc_next[i] > P["osc_threshold"] for i in range(osc_next.shape[0])])))
    run = _all([healthy, ca.logic_not(lost_latched), ca.logic_not(osc_latched)])
    fault = (FAULT_INPUT * in_bad
             + FAULT_SINGULAR * _all([inputs_ok, mem_ok, singular])   # K at a sound estimate
             + FAULT_STALE * is_stale
             + FAULT_PARAM * ca.logic_and(inputs_ok, ca.logic_not(params_ok))
             + FAULT_OVERFLOW * _all([params_ok, mem_ok, ca.logic_not(computed_ok)])
             + FAULT_TRACKING * lost_latched
             + FAULT_OSCILLATION * osc_latched)
    omega_out = ca.if_else(run, omega_new, 0)

    # --- the memory the next period starts from: the model advanced with what the servos got --
    # (a stop commands 0, and the model follows the servos running down)
    q_next, v_next = _advance(q_now, omega_out, M["v_est"], P, model.platform, h_eff,
                              ca.logic_and(one_period, inputs_ok))
    mem_next = memory.packed(dict(
        readings=readings, last_seq=ca.if_else(seq_ok, seq, M["last_seq"]),
        age=age_next, lost=lost_next, osc=osc_next, lost_latched=lost_latched, osc_latched=osc_latched,
        u_prev=omega_out, du_last=du_last_next, v_est=v_next, q_est=q_next,
        q_hist=ca.vertcat(*([q_now] + hist)[:max_delay]) if max_delay else ca.SX(0, 1)))
    mem_next = ca.if_else(mem_ok, mem_next, 0)
    s_kept = ca.if_else(_all_finite(s), s, 0)   # a stopped step keeps s, unless s is the fault
    outputs = [
        omega_out,
        ca.if_else(run, s_new, s_kept),
        mem_next,
        fault,
        err,
        ca.if_else(run, ca.if_else(u_cmd >= hi, 1, 0) - ca.if_else(u_cmd <= lo, 1, 0), 0),
        ca.if_else(ca.logic_and(inputs_ok, mem_ok), r, 0),
        ca.if_else(ca.logic_and(inputs_ok, mem_ok), s_l, 0),
    ]
    return ca.Function(name or f"step_{solver}", [t, q_meas, s, r_p, dr_p, p, seq, hold, mem], outputs,
                       STEP_INPUTS, STEP_OUTPUTS)


def config_step(config, model, solver: str, name: str | None = None) -> ca.Function:
    """The step of `config`'s robot at its period, for `solver`, with its delay history."""
    return controller_step(model, ParamLayout.for_arms(config.m), config.period, solver, name,
                           max_delay=config.max_delay_periods)
