"""The controller step at a fixed period h, in stages: estimator, law, command shaping, monitors.

    estimator  (pcvcc.controller.estimator)  the configuration now from a late, noisy or missing
                                             reading: the predictor over the time since the last
                                             call and the reading's age, the Kalman correction
    law        (pcvcc.controller.law)        the paper's Eq. 27 / Eq. 37 sampled at the estimate,
                                             aimed at the path's point at the end of the period
    command    (pcvcc.controller.command)    lag compensation, sag compensation, recovery ramp,
                                             acceleration limit
    monitors   (pcvcc.controller.monitors)   faults: inputs, stale, overflow, tracking lost,
                                             oscillation, innovation; latches

Each stage is a CasADi Function of its own (<name>_estimator, <name>_law_<solver>,
<name>_finish_<solver>); the step is their composition. Generated as calls (`staged`), each stage
would keep only its own values live against the Cortex-M's FPU registers, but the calls' glue
(every intermediate copied through the work array, every input read through a pointer) costs
more than it saves: measured on the Cortex-M4F, 9459-10400 instructions per step staged against
8028 inlined (docs/benchmarks.md, "On microcontrollers"). So the generated step inlines them into one graph, and the stages are the
modules a reader finds the maths in. The Python backend evaluates the same graph, so Python and
C agree to the bit.

The step assumes its parameters valid: they are checked when set (pcvcc.controller.param_check),
by the runtime, the FMU and the Python backend, not every period.
"""

from __future__ import annotations

import casadi as ca

from pcvcc.controller import command, estimator, law, monitors

from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import ParamLayout
from pcvcc.controller.ports import STEP_IN, STEP_INPUTS, STEP_OUT, STEP_OUTPUTS, port_sizes  # noqa: F401
from pcvcc.layout import Layout

# the estimator's fields of the memory, in the memory's order (the rest are the command's and monitors')
_ESTIMATOR_FIELDS = ("readings", "last_seq", "stale", "t_prev", "bias", "v_est", "q_est", "q_moved", "mis_taken")
_EST_OUT = ("ok", "fresh", "periods", "q_now", "v_now", "bias", "settled", "innov", "scored", "servo_innov", "phi",
            "motion", "est_mem")
# what the monitors read of the estimate besides the innovation score (pcvcc.controller.monitors.mismatch)
_MISMATCH_IN = ("scored", "servo_innov", "phi", "motion")
_LAW_OUT = ("omega", "omega_ff", "lo", "hi", "s_new", "err", "r", "s_l", "singular", "path_ok", "ok")
# common subexpressions merged (the kinematics builds sin and cos of a joint more than once)
_OPTIONS = {"cse": True}


def _dense(outputs: list) -> list:
    """Every output dense: a structurally zero entry would be left unwritten by the C."""
    return [ca.densify(o) for o in outputs]


def _symbols(kind, sizes: dict[str, int], names, ports) -> list:
    by_name = {p.name: p for p in ports}
    return [kind.sym(n, sizes[by_name[n].size]) for n in names]


def _estimator_function(model, layout: ParamLayout, memory: Layout, h: float, max_delay: int, name: str):
    sizes = port_sizes(model.m, layout.size, memory.size)
    t, q, age, seq, hold, p, mem = _symbols(ca.SX, sizes, ("t", "q", "age", "seq", "hold", "p", "mem"), STEP_IN)
    est = estimator.estimate(t, q, age, seq, hold, layout.unpack(p), memory.unpack(mem), model.platform, h,
                             max_delay)
    est_mem = ca.vertcat(*[ca.vec(est.memory[f]) for f in _ESTIMATOR_FIELDS])
    return ca.Function(name, [t, q, age, seq, hold, p, mem],
                       _dense([est.ok, est.fresh, est.periods, est.q_now, est.v_now, est.bias, est.settled, est.innov,
                               est.scored, est.servo_innov, est.phi, est.motion, est_mem]),
                       ["t", "q", "age", "seq", "hold", "p", "mem"], list(_EST_OUT), _OPTIONS)


def _law_function(solver: str, model, layout: ParamLayout, h: float, name: str):
    t, s, r_p, dr_p, ddr_p = (ca.SX.sym(n, k) for n, k in (("t", 1), ("s", 6), ("r_p", 6), ("dr_p", 6), ("ddr_p", 6)))
    q, p, periods = ca.SX.sym("q_now", model.nq), ca.SX.sym("p", layout.size), ca.SX.sym("periods")
    out = law.law(solver, t, q, s, r_p, dr_p, ddr_p, layout.unpack(p), model, h, periods * h)
    return ca.Function(name, [t, q, s, r_p, dr_p, ddr_p, p, periods],
                       _dense([out.omega, out.omega_ff, out.lo, out.hi, out.s_new, out.err, out.r, out.s_l, out.singular, out.path_ok,
                               out.ok]),
                       ["t", "q_now", "s", "r_p", "dr_p", "ddr_p", "p", "periods"], list(_LAW_OUT), _OPTIONS)


def _finish_function(solver: str, model, layout: ParamLayout, memory: Layout, name: str):
    n, nq = model.n_omega, model.nq
    est_size = sum(memory.field(f).size for f in _ESTIMATOR_FIELDS)
    sym = ca.SX.sym
    omega, omega_ff, lo, hi, s_new, err, r, s_l, singular, path_ok, law_ok = (
        sym("omega", n), sym("omega_ff", n), sym("lo", n), sym("hi", n), sym("s_new", 6), sym("err"), sym("r", 6), sym("s_l", 3),
        sym("singular"), sym("path_ok"), sym("law_ok"))
    ok, fresh, periods, v_now, bias, settled, innov, est_mem = (
        sym("ok"), sym("fresh"), sym("periods"), sym("v_now", n), sym("bias", nq), sym("settled"), sym("innov"),
        sym("est_mem", est_size))
    mis = {"scored": sym("scored"), "servo_innov": sym("servo_innov", n), "phi": sym("phi", n),
           "motion": sym("motion", n)}
    s, p, mem = sym("s", 6), sym("p", layout.size), sym("mem", memory.size)
    P, M = layout.unpack(p), memory.unpack(mem)
    cmd = command.shape(omega, omega_ff, lo, hi, v_now, M["v_ff"], bias[3:], M["ramping"], P,
                        periods == 1)
    E = dict(zip(_ESTIMATOR_FIELDS, ca.vertsplit(est_mem, _offsets(memory))))
    inputs_ok = ok * path_ok   # the reading's and the path's
    # the monitors read the command as shaped (a bad input or an overflow may leave it NaN: they
    # only compare it, and count only while the law runs)
    dec = monitors.decide(solver, inputs_ok=inputs_ok, law_ok=law_ok, settled=settled, stale=E["stale"],
                          singular=singular, err=err, u=cmd.u, innov=innov, fresh=fresh, periods=periods, est=mis,
                          P=P, M=M)
    # the command where it runs, else 0: nothing of a NaN may reach the servos or the memory (a
    # select, not a product; running implies the inputs and the law sound)
    u_out = ca.if_else(dec.run, cmd.u, 0)
    # a select (its "not run" shared with s's below): one operation fewer than c a + (1 - c) b,
    # the same numbers
    ramping = ca.if_else(dec.run, ca.fmax(M["ramping"] - 1, 0), P["ramp_periods"])
    # stopped, the feed-forward's share of the servos decays with them: it restarts from nothing (a
    # select: a bad input leaves the feed-forward NaN)
    mem_next = memory.packed(dict(E, u_prev=u_out, ramping=ramping, v_ff=ca.if_else(dec.run, cmd.v_ff, 0),
                                  **dec.memory, **monitors.step_envelope(u_out, P, M)))
    outputs = [u_out, ca.if_else(dec.run, s_new, s), mem_next, dec.fault, err, ca.if_else(dec.run, cmd.active, 0), r, s_l]
    return ca.Function(name, [omega, omega_ff, lo, hi, s_new, err, r, s_l, singular, path_ok, law_ok,
                              ok, fresh, periods, v_now, bias, settled, innov, *[mis[k] for k in _MISMATCH_IN],
                              est_mem, s, p, mem], _dense(outputs),
                       ["omega_law", "omega_ff", "lo", "hi", "s_new", "err", "r_law", "s_l_law", "singular", "path_ok", "law_ok",
                        "ok", "fresh", "periods", "v_now", "bias", "settled", "innov", *_MISMATCH_IN, "est_mem", "s", "p",
                        "mem"],
                       STEP_OUTPUTS, _OPTIONS)


def _offsets(memory: Layout) -> list[int]:
    out, at = [0], 0
    for f in _ESTIMATOR_FIELDS:
        at += memory.field(f).size
        out.append(at)
    return out


def stage_functions(model, layout: ParamLayout, h: float, solver: str, prefix: str, *,
                    max_delay: int = 2) -> tuple[ca.Function, ca.Function, ca.Function]:
    """The step's stages as SX Functions: (estimator, law, finish), named <prefix>_estimator,
    <prefix>_law_<solver>, <prefix>_finish_<solver>."""
    memory = memory_layout(model.m, max_delay)
    return (_estimator_function(model, layout, memory, h, max_delay, f"{prefix}_estimator"),
            _law_function(solver, model, layout, h, f"{prefix}_law_{solver}"),
            _finish_function(solver, model, layout, memory, f"{prefix}_finish_{solver}"))


def controller_step(model, layout: ParamLayout, h: float, solver: str = "tracking", name: str | None = None, *,
                    max_delay: int = 2, staged: bool = False, prefix: str = "pcvcc") -> ca.Function:
    """The step as a Function of STEP_IN (pcvcc.controller.ports) with outputs STEP_OUT.

    Args:
        model: the robot's RobotModel.
        layout: the parameter vector's layout.
        h: control period [s].
        solver: "tracking" (Eq. 27) or "adjust" (Eq. 37, no end-effector task).
        name: the Function's name (default "step_<solver>").
        max_delay: the longest delay [periods] the step can be told (its history's length).
        staged: compose the stages as calls (MX, for measuring the staged C); False (the
            default, what is generated) inlines them into one SX graph. The values are the same.
        prefix: the stage Functions' name prefix.
    """
    if h <= 0:
        raise ValueError(f"control period must be > 0, got {h}")
    if solver not in ("tracking", "adjust"):
        raise ValueError(f"unknown solver {solver!r} (allowed: tracking, adjust)")
    memory = memory_layout(model.m, max_delay)
    est_f, law_f, fin_f = stage_functions(model, layout, h, solver, prefix, max_delay=max_delay)
    kind = ca.MX if staged else ca.SX
    sizes = port_sizes(model.m, layout.size, memory.size)
    ins = _symbols(kind, sizes, STEP_INPUTS, STEP_IN)
    x = dict(zip(STEP_INPUTS, ins))
    est = dict(zip(_EST_OUT, est_f(x["t"], x["q"], x["age"], x["seq"], x["hold"], x["p"], x["mem"])))
    lw = dict(zip(_LAW_OUT, law_f(x["t"], est["q_now"], x["s"], x["r_p"], x["dr_p"], x["ddr_p"], x["p"],
                                  est["periods"])))
    outs = fin_f(lw["omega"], lw["omega_ff"], lw["lo"], lw["hi"], lw["s_new"], lw["err"], lw["r"], lw["s_l"], lw["singular"],
                 lw["path_ok"], lw["ok"], est["ok"], est["fresh"], est["periods"], est["v_now"], est["bias"], est["settled"],
                 est["innov"], *[est[k] for k in _MISMATCH_IN], est["est_mem"], x["s"], x["p"], x["mem"])
    return ca.Function(name or f"step_{solver}", ins, _dense(list(outs)) if not staged else list(outs),
                       STEP_INPUTS, STEP_OUTPUTS, {} if staged else _OPTIONS)


def config_step(config, model, solver: str, name: str | None = None, *, staged: bool = False) -> ca.Function:
    """The step of `config`'s robot at its period, for `solver`, with its delay history."""
    return controller_step(model, ParamLayout.for_arms(config.m), config.period, solver, name,
                           max_delay=config.max_delay_periods, staged=staged, prefix=config.name)
