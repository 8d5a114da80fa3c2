"""The checks of what is set rather than computed: the parameters, and a memory restored from
outside (an FMU state). Generated as <name>_check_params and <name>_check_memory beside the steps,
so the runtime, the FMU, the MCU programs and the Python backend apply one rule.

The step assumes its parameters valid and its memory its own: checking them every period cost
the Cortex-M7 900 and the M4F 1358 instructions per call for something that changes only when
someone sets it. Each check returns one flag per entry (1: refused), so a caller can name the
entry and its range.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pcvcc.controller.faults import INPUT_LIMIT
from pcvcc.controller.memory import COUNTERS, LATCHES, READINGS_CAP, memory_layout
from pcvcc.controller.params import BIG, ParamLayout, Range, param_ranges


def _refused(x: ca.SX, rng: Range) -> ca.SX:
    """1 for each entry of x outside `rng` (NaN included: every comparison with it is false)."""
    lo_ok = x > rng.lo if rng.open_lo else x >= rng.lo
    hi_ok = x < rng.hi if rng.open_hi else x <= rng.hi
    ok = ca.logic_and(lo_ok, hi_ok)
    if rng.count:
        ok = ca.logic_and(ok, ca.floor(x) == x)
    return ca.logic_not(ok)


def params_refused(p: ca.SX, layout: ParamLayout, max_delay: int) -> ca.SX:
    """One flag per entry of p: outside its field's range (pcvcc.controller.params), or breaking a
    relation between fields (theta_max below theta_min flags theta_max; b = 0 flags b: its sign
    is used)."""
    P = layout.unpack(p)
    ranges = param_ranges(max_delay)
    flags = {f.name: _refused(P[f.name], ranges[f.name]) for f in layout.fields}
    flags["theta_max"] = ca.logic_or(flags["theta_max"], P["theta_max"] < P["theta_min"])
    flags["b"] = ca.logic_or(flags["b"], P["b"] == 0)
    return ca.vertcat(*[flags[f.name] for f in layout.fields])


def memory_refused(s: ca.SX, mem: ca.SX, m: int, max_delay: int) -> tuple[ca.SX, ca.SX]:
    """Flags per entry of s and of the memory: what the step itself could not have written. Every
    entry finite and within INPUT_LIMIT; counters whole and >= 0 (the readings up to READINGS_CAP);
    latches 0 or 1; the scores in their ranges."""
    layout = memory_layout(m, max_delay)
    M = layout.unpack(mem)
    rules = {name: Range(0, BIG, count=True) for name in COUNTERS}
    rules["readings"] = Range(0, READINGS_CAP, count=True)
    rules.update({name: Range(0, 1, count=True) for name in LATCHES})
    rules["osc"] = Range(0.0, 1.0)
    rules["osc_dir"] = Range(-1, 1, count=True)
    rules["innov"] = Range(0.0, BIG)
    rules.update({name: Range(0.0, BIG) for name in ("step_wheels", "step_joints")})
    flags = []
    for f in layout.fields:
        rng = rules.get(f.name, Range(-INPUT_LIMIT, INPUT_LIMIT))
        flags.append(_refused(M[f.name], rng) if f.size else ca.SX(0, 1))
    return _refused(s, Range(-INPUT_LIMIT, INPUT_LIMIT)), ca.vertcat(*flags)


def check_functions(config, prefix: str) -> dict[str, ca.Function]:
    """{"params": <prefix>_check_params(p) -> bad, "memory": <prefix>_check_memory(s, mem) ->
    (bad_s, bad_mem)} for `config`'s arms and history."""
    layout = ParamLayout.for_arms(config.m)
    p = ca.SX.sym("p", layout.size)
    params = ca.Function(f"{prefix}_check_params", [p], [ca.densify(params_refused(p, layout, config.max_delay_periods))],
                         ["p"], ["bad"], {"cse": True})
    n_mem = memory_layout(config.m, config.max_delay_periods).size
    s, mem = ca.SX.sym("s", 6), ca.SX.sym("mem", n_mem)
    bad_s, bad_mem = memory_refused(s, mem, config.m, config.max_delay_periods)
    memory = ca.Function(f"{prefix}_check_memory", [s, mem], [ca.densify(bad_s), ca.densify(bad_mem)],
                         ["s", "mem"], ["bad_s", "bad_mem"], {"cse": True})
    return {"params": params, "memory": memory}


def refused_entries(config, p) -> list[int]:
    """The indices of p's refused entries (empty: p is valid), by the generated rule's Function."""
    f = check_functions(config, "check")["params"]
    return [int(i) for i in np.flatnonzero(np.asarray(f(p)).ravel())]

