"""The generated headers, rendered from the resolved config alone (<name>_resolved.json).

Two headers, split along what a program needs:

* ``<name>_interface.h`` (through the fixed name ``pcvcc_model.h``): the controller's interface for
  firmware: dimensions, period, the parameter layout with names and ranges, the step's ports as
  structs and their wiring, the memory, fault bits and words, work sizes, the step functions by
  solver. It names no task, path, plant or log: a firmware project includes it, compiles
  <name>_controller.c and the hand-written runtime, and has the controller.
* ``<name>_simulation.h`` (through ``pcvcc_sim.h``): what the simulated world around it needs: the
  plant, sensor, measurement, log-row and path functions' ports, the task table, the plant table
  and the log layout. Only the harness, the FMU core and the emulator's closed-loop program
  include it.

Names are written once, model-independent (PCVCC_NQ, pcvcc_step_in): a program is compiled against
one model. Everything comes from the resolved data, so the header and the JSON cannot disagree.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pcvcc.codegen.fmu_layout import default_task

WORD = 100  # wrap long initialisers near this column
MODEL_HEADER = "pcvcc_model.h"   # the firmware interface, under the one fixed name the runtime includes
SIM_HEADER = "pcvcc_sim.h"       # the simulation header, under its fixed name


def c_double(x: float) -> str:
    """A C double literal that reads back as exactly `x` (Python's shortest round-trip repr)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write {x!r} as a C constant")
    text = repr(x)
    return text if ("." in text or "e" in text) else text + ".0"


def c_real(x: float, single: bool) -> str:
    """A casadi_real literal: a double's (c_double), or in single precision the float nearest it
    with an f suffix (what the generated C's constants are, codegen/emit.py)."""
    if not single:
        return c_double(x)
    text = np.format_float_scientific(np.float32(x), unique=True, trim="0", exp_digits=2)
    return f"{text}f"


def c_string(text: str) -> str:
    out = text.replace("\\", "\\\\").replace('"', '\\"')
    return f'"{out}"'


def c_comment(text: str) -> str:
    return text.replace("*/", "* /")


def _wrap(items: list[str], indent: str) -> list[str]:
    lines, line = [], ""
    for item in items:
        piece = item + ","
        if line and len(indent) + len(line) + 1 + len(piece) > WORD:
            lines.append(indent + line)
            line = piece
        else:
            line = f"{line} {piece}" if line else piece
    if line:
        lines.append(indent + line)
    return lines


def _define(name: str, value: str, comment: str = "") -> str:
    text = f"#define {name} {value}"
    if comment:
        text = f"{text.ljust(56)} /* {c_comment(comment)} */"
    return text


def _ports(resolved: dict[str, Any], keys: list[str]) -> list[str]:
    """Each role's port indices and sizes: PCVCC_<ROLE>_IN_<PORT>, ..._SIZE."""
    out = []
    roles = resolved["roles"]
    for key in keys:
        role = roles[key]
        R = f"PCVCC_{key.upper()}_"
        out.append(f"/* {key}: {', '.join(role['functions'].values())} */")
        out.append(_define(f"{R}N_IN", str(len(role["inputs"]))))
        out.append(_define(f"{R}N_OUT", str(len(role["outputs"]))))
        for kind, ports in (("IN", role["inputs"]), ("OUT", role["outputs"])):
            for index, port in enumerate(ports):
                out.append(_define(f"{R}{kind}_{port['name'].upper()}", str(index)))
                out.append(_define(f"{R}{kind}_{port['name'].upper()}_SIZE", str(port["size"])))
    return out


def _work(resolved: dict[str, Any], keys: list[str], prefix: str) -> list[str]:
    """Work sizes of every function of the roles `keys`, and their largest (at least 1)."""
    functions = resolved["functions"]
    names = [f for key in keys for f in resolved["roles"][key]["functions"].values()]
    out = []
    for fname in names:
        fn = functions[fname]
        out.append(f"/* {fname}: {fn['n_operations']} operations */")
        for sz in ("sz_arg", "sz_res", "sz_iw", "sz_w"):
            out.append(_define(f"PCVCC_{fname.upper()}_{sz.upper()}", str(fn[sz])))
    out.append("/* The largest, and at least 1 so that each can size a C array */")
    for sz in ("sz_arg", "sz_res", "sz_iw", "sz_w"):
        out.append(_define(f"{prefix}MAX_{sz.upper()}", str(max([1] + [functions[f][sz] for f in names]))))
    return out


def _field_table(kind: str, fields: list[dict], ranges: bool) -> list[str]:
    """A table of a vector's fields: name, offset, size, unit and (parameters) the allowed range."""
    out = [f"/* The {kind} vector's fields, for messages: name, offset, size, unit"
           + (", the allowed range in words */" if ranges else " */"),
           f"#define PCVCC_N_{kind.upper()}_FIELDS {len(fields)}",
           f"static const pcvcc_field pcvcc_{kind}_fields[PCVCC_N_{kind.upper()}_FIELDS] = {{"]
    for f in fields:
        rng = c_string(f["range"]) if ranges else "\"\""
        out.append(f"  {{{c_string(f['name'])}, {f['offset']}, {f['size']}, {c_string(f['unit'])}, {rng}}},")
    out.append("};")
    return out


def _struct(name: str, members: list[tuple[str, int, str]], comment: str) -> list[str]:
    out = [f"/* {comment} */", "typedef struct {"]
    for member, size, text in members:
        decl = f"casadi_real {member};" if size == 1 else f"casadi_real {member}[{size}];"
        out.append(f"  {decl.ljust(34)} /* {size}: {c_comment(text)} */")
    out.append(f"}} {name};")
    return out


def _step_structs(resolved: dict[str, Any]) -> list[str]:
    """pcvcc_step_in, pcvcc_memory and pcvcc_step_out from the step's port table, and the wiring
    of a call's arg/res arrays to them (pcvcc_step_ports)."""
    step = resolved["step_ports"]
    ins = step["inputs"]
    memory = [p for p in ins if p["memory"]]
    given = [p for p in ins if not p["memory"] and p["name"] != "p"]
    outs = [p for p in step["outputs"] if not p["memory"]]
    out = _struct("pcvcc_step_in", [(p["name"], p["size"], p["description"]) for p in given],
                  "What one controller step is given besides its parameters and memory")
    out += [""] + _struct("pcvcc_memory", [(p["name"], p["size"], p["description"]) for p in memory],
                          "The controller's memory from one period to the next: zeros at the start")
    out += [""] + _struct("pcvcc_step_out", [(p["name"], p["size"], p["description"]) for p in outs],
                          "What one controller step returns besides the next memory")
    out += ["",
            "/* A step call's inputs and outputs wired to the structs (arg and res of CasADi's calling",
            " * convention); `next` receives the memory after the step. */",
            "static inline void pcvcc_step_ports(const pcvcc_step_in *in, const casadi_real *p, const pcvcc_memory *mem,",
            "                                    pcvcc_memory *next, pcvcc_step_out *out, const casadi_real **arg,",
            "                                    casadi_real **res) {"]
    for p in ins:
        idx = f"PCVCC_STEP_IN_{p['name'].upper()}"
        src = "p" if p["name"] == "p" else f"mem->{p['name']}" if p["memory"] else f"in->{p['name']}"
        amp = "&" if (p["size"] == 1 and p["name"] != "p") else ""
        out.append(f"  arg[{idx}] = {amp}{src};")
    for p in step["outputs"]:
        idx = f"PCVCC_STEP_OUT_{p['name'].upper()}"
        dst = f"next->{p['name'][:-len('_next')]}" if p["memory"] else f"out->{p['name']}"
        amp = "&" if p["size"] == 1 else ""
        out.append(f"  res[{idx}] = {amp}{dst};")
    out.append("}")
    return out


def render_interface_header(resolved: dict[str, Any], first_line: str) -> str:
    """The text of <name>_interface.h (module docstring)."""
    model = resolved["model"]
    name = model["name"]
    gen = resolved["generator"]
    roles = resolved["roles"]
    out = [f"/* {first_line} */",
           f"/* {name}_interface.h: the controller of model '{name}' for firmware: dimensions, period, parameter",
           " * layout and ranges, the step's ports, memory, fault bits, work sizes (rendered from",
           f" * {name}_resolved.json). It names no task, path, plant or log (those are {name}_simulation.h's). */",
           "#ifndef PCVCC_INTERFACE_H", "#define PCVCC_INTERFACE_H", "",
           f'#include "{name}_controller.h"', "",
           "/* Provenance */",
           _define("PCVCC_MODEL_NAME", c_string(name)),
           _define("PCVCC_VERSION", c_string(gen["pcvcc"])),
           _define("PCVCC_CASADI_VERSION", c_string(gen["casadi"])),
           _define("PCVCC_PINOCCHIO_VERSION", c_string(gen["pinocchio"])),
           _define("PCVCC_SINGLE_PRECISION", "1" if gen["casadi_options"]["casadi_real"] == "float" else "0",
                   "casadi_real is float (1) or double (0)"),
           "", "/* Dimensions */",
           _define("PCVCC_M", str(model["m"]), "joints per arm"),
           _define("PCVCC_NQ", str(model["nq"]), "configuration q = (x_sp, y_sp, mu, phi_l, phi_r, theta_l, theta_r)"),
           _define("PCVCC_N_OMEGA", str(model["n_omega"]), "controlled velocities (phi_l', phi_r', theta_l', theta_r')"),
           _define("PCVCC_NP", str(model["np"]), "controller parameter vector p"),
           _define("PCVCC_MEM_SIZE", str(sum(f["size"] for f in resolved["memory"])),
                   "the step's memory besides s (pcvcc/controller/memory.py)"),
           _define("PCVCC_WHEEL_RADIUS", c_double(resolved["platform"]["r_w"]), "drive-wheel radius r_w [m]"),
           _define("PCVCC_HALF_AXLE", c_double(resolved["platform"]["a"]), "half axle length a [m]"),
           "", "/* Timing: the steps are generated for this period */",
           _define("PCVCC_RATE_HZ", c_double(model["rate_hz"]), "control rate [Hz]"),
           _define("PCVCC_PERIOD", c_double(model["period_s"]), "control period h = 1 / rate [s]"),
           "", "/* Parameter layout: offset into p and size of each field */"]
    for field in resolved["parameters"]:
        key = f"PCVCC_P_{field['name'].upper()}"
        out.append(_define(key, str(field["offset"]), f"[{field['unit']}] {field['range']}: {field['description']}"))
        out.append(_define(f"{key}_SIZE", str(field["size"])))
    block = resolved["controller_block"]
    out += [_define("PCVCC_P_CTL", str(block["offset"]), "what the law is told: the block a plant scenario replaces"),
            _define("PCVCC_P_CTL_SIZE", str(block["size"])), "",
            "typedef struct { const char *name; int offset, size; const char *unit, *range; } pcvcc_field;"]
    out += _field_table("param", resolved["parameters"], True)
    out += [""] + _field_table("memory", resolved["memory"], False)
    _, task = default_task(resolved)
    out += ["", f"/* The config's parameters and start pose (its task {task['name']}'s): a firmware's starting point */",
            "static const casadi_real pcvcc_default_params[PCVCC_NP] = {"]
    single = gen["casadi_options"]["casadi_real"] == "float"
    out += _wrap([c_real(v, single) for v in task["params"]["pcvcc"]], "  ")
    out += ["};", "static const casadi_real pcvcc_default_q[PCVCC_NQ] = {"]
    out += _wrap([c_real(v, single) for v in task["q0"]], "  ")
    out += ["};"]
    out += ["", "/* Ports: each function's input and output indices and sizes. The controller's functions read and",
            " * write every port: a caller connects them all (pcvcc_step_ports does), no NULL. */"]
    out += _ports(resolved, resolved["firmware_roles"])
    out += [""] + _step_structs(resolved)

    faults = resolved["faults"]
    by_bit = sorted(faults["bits"].items(), key=lambda kv: kv[1])
    out += ["", "/* Fault bits of the step's `fault` output (pcvcc/controller/faults.py) */"]
    out += [_define(f"PCVCC_FAULT_{k.upper()}", str(v)) for k, v in by_bit]
    out.append(_define("PCVCC_FAULT_STOPPING", str(faults["stopping"]), "bits that stop the robot (omega = 0)"))
    out.append(_define("PCVCC_FAULT_LATCHED", str(faults["latched"]), "bits that latch: the robot stays stopped"))
    out.append(_define("PCVCC_N_FAULTS", str(len(by_bit))))
    out += ["/* Each fault bit in words, for messages, in bit order */",
            "typedef struct { int bit; const char *words; } pcvcc_fault_name;",
            "static const pcvcc_fault_name pcvcc_fault_names[PCVCC_N_FAULTS] = {"]
    out += [f"  {{PCVCC_FAULT_{k.upper()}, {c_string(faults['words'][k])}}}," for k, _ in by_bit]
    out.append("};")

    out += ["", "/* Work per call (CasADi sz_arg, sz_res, sz_iw, sz_w): callers pass arrays this large */"]
    out += _work(resolved, resolved["firmware_roles"], "PCVCC_")
    solvers = resolved["solvers"]
    out += ["", "/* The controller steps, by solver */"]
    out += [_define(f"PCVCC_SOLVER_{s.upper()}", str(i)) for i, s in enumerate(solvers)]
    out += [_define("PCVCC_N_SOLVERS", str(len(solvers))),
            "typedef int (*pcvcc_function)(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w,",
            "                              int mem);",
            "static const char *const pcvcc_solver_names[PCVCC_N_SOLVERS] = {"
            + ", ".join(c_string(s) for s in solvers) + "};",
            "static const pcvcc_function pcvcc_step_functions[PCVCC_N_SOLVERS] = {"
            + ", ".join(roles["step"]["functions"][s] for s in solvers) + "};",
            _define("pcvcc_check_params", roles["check_params"]["functions"]["check_params"]),
            _define("pcvcc_check_memory", roles["check_memory"]["functions"]["check_memory"]),
            "", "#endif /* PCVCC_INTERFACE_H */", ""]
    return "\n".join(out)


def render_simulation_header(resolved: dict[str, Any], first_line: str) -> str:
    """The text of <name>_simulation.h (module docstring)."""
    model = resolved["model"]
    name = model["name"]
    roles = resolved["roles"]
    sim_roles = resolved["simulation_roles"]
    out = [f"/* {first_line} */",
           f"/* {name}_simulation.h: the simulated world around the controller of model '{name}': its plant,",
           " * sensor, measurement, log row and paths, the task and plant tables and the log layout (rendered",
           f" * from {name}_resolved.json). The harness, the FMU core and the emulator's closed loop include it. */",
           "#ifndef PCVCC_SIMULATION_H", "#define PCVCC_SIMULATION_H", "",
           f'#include "{MODEL_HEADER}"']
    out += [f'#include "{h}"' for h in resolved["simulation_headers"]]
    out += ["", _define("PCVCC_PLANT_SUBSTEPS", str(model["plant_substeps"]), "RK4 steps per period in the plant step"),
            "", "/* Ports of the simulation's functions */"]
    out += _ports(resolved, sim_roles)
    out += ["", "/* Work per call of the simulation's functions */"]
    out += _work(resolved, sim_roles, "PCVCC_SIM_")

    columns = resolved["log"]["columns"]
    out += ["", "/* Log: one row per control instant, these columns (the row: the generated pcvcc_log_row) */",
            _define("PCVCC_LOG_N_COLUMNS", str(len(columns))),
            "#define PCVCC_LOG_HEADER \\"]
    for i in range(0, len(columns), 8):
        chunk = ",".join(columns[i:i + 8]) + ("," if i + 8 < len(columns) else "")
        out.append(f"  {c_string(chunk)}" + (" \\" if i + 8 < len(columns) else ""))
    out.append(_define("pcvcc_log_row", roles["log"]["functions"]["log"]))

    tasks = resolved["tasks"]
    schemes = resolved["schemes"]
    out += ["", "/* Tasks */",
            _define("PCVCC_N_TASKS", str(len(tasks))),
            _define("PCVCC_N_SCHEMES", str(len(schemes))),
            _define("PCVCC_MAX_STEPS", str(max(t["steps"] for t in tasks)), "longest task, in periods")]
    out += [_define(f"PCVCC_SCHEME_{s.upper().replace('-', '_')}", str(i)) for i, s in enumerate(schemes)]
    out += ["",
            "typedef struct {",
            "  const char *name;",
            "  int solver;                    /* PCVCC_SOLVER_* */",
            "  double duration;               /* [s] */",
            "  long steps;                    /* periods in duration: round(duration / h) */",
            "  double q0[PCVCC_NQ];           /* nq: initial configuration */",
            "  double r0[6];                  /* 6: both hands' start points r(q0), where the path starts [m] */",
            "  double p[PCVCC_N_SCHEMES][PCVCC_NP]; /* schemes x np: parameter vector per scheme */",
            "  pcvcc_function path;           /* r_p(t), r_p'(t), r_p''(t) of this task */",
            "  const char *path_name;",
            "} pcvcc_task;",
            "",
            "static const char *const pcvcc_scheme_names[PCVCC_N_SCHEMES] = {"
            + ", ".join(c_string(s) for s in schemes) + "};",
            "",
            "static const pcvcc_task pcvcc_tasks[PCVCC_N_TASKS] = {"]
    for t in tasks:
        out.append(f"  {{ /* {c_comment(t['description'])} */")
        out.append(f"    {c_string(t['name'])}, PCVCC_SOLVER_{t['solver'].upper()}, {c_double(t['duration'])}, "
                   f"{t['steps']},")
        out.append("    { /* q0 */")
        out += _wrap([c_double(v) for v in t["q0"]], "      ")
        out.append("    },")
        out.append("    { /* r0 */")
        out += _wrap([c_double(v) for v in t["r0"]], "      ")
        out.append("    },")
        out.append("    {")
        for s in schemes:
            out.append(f"      {{ /* p, {s} */")
            out += _wrap([c_double(v) for v in t["params"][s]], "        ")
            out.append("      },")
        out.append("    },")
        out.append(f"    {t['path_function']}, {c_string(t['path_function'])},")
        out.append("  },")
    out.append("};")

    plants, world = resolved["plants"], resolved["world"]
    n_w = sum(f["size"] for f in world)
    out += ["", "/* Plants: the config's plant table, for the harness's simulated world (firmware_sim/world/pcvcc_world.c).",
            " * w is each plant's data vector (pcvcc/tasks/world.py), ctl what the law is told: it replaces the",
            " * block of p at PCVCC_P_CTL. */",
            _define("PCVCC_N_PLANTS", str(len(plants))),
            _define("PCVCC_MAX_PLANT_DELAY", str(max(pl["age_max"] for pl in plants)),
                    "oldest reading delivered [periods]"),
            _define("PCVCC_N_W", str(n_w), "a plant's data vector w")]
    for f in world:
        out.append(_define(f"PCVCC_W_{f['name'].upper()}", str(f["offset"]), f"[{f['unit']}] {f['description']}"))
        out.append(_define(f"PCVCC_W_{f['name'].upper()}_SIZE", str(f["size"])))
    out += ["",
            "typedef struct {",
            "  const char *name;",
            "  const char *description;",
            "  int age_min, age_max;          /* each reading is a..b periods old (uniform; a = b: a fixed delay) */",
            "  int age_known;                 /* 1: the step is given each reading's age (else -1) */",
            "  int dropout_every;             /* readings go missing about every this many periods (0: never) ... */",
            "  int dropout_min, dropout_max;  /* ... for a..b periods */",
            "  double jitter;                 /* each period's true duration is uniform in (1 +- this) h */",
            "  unsigned long long seed;       /* of the random generator (pcvcc/tasks/noise.py) */",
            "  double w[PCVCC_N_W];           /* the plant's data */",
            "  double ctl[PCVCC_P_CTL_SIZE];  /* what the law is told: p's block at PCVCC_P_CTL */",
            "} pcvcc_plant_spec;",
            "",
            "static const pcvcc_plant_spec pcvcc_plants[PCVCC_N_PLANTS] = {"]
    for pl in plants:
        out.append(f"  {{ {c_string(pl['name'])}, {c_string(pl['description'])}, {pl['age_min']}, {pl['age_max']}, "
                   f"{pl['age_known']}, {pl['dropout_every']}, {pl['dropout_min']}, {pl['dropout_max']}, "
                   f"{c_double(pl['jitter'])}, {pl['seed']}ULL,")
        out.append("    { /* w */")
        out += _wrap([c_double(v) for v in pl["world"]], "      ")
        out.append("    },")
        out.append("    { /* ctl */")
        out += _wrap([c_double(v) for v in pl["controller"]], "      ")
        out.append("    },")
        out.append("  },")
    out.append("};")
    for key in ("plant", "sense", "measure"):
        out.append(_define(f"pcvcc_{key}", next(iter(roles[key]["functions"].values()))))
    out += ["", "#endif /* PCVCC_SIMULATION_H */", ""]
    return "\n".join(out)


def render_entry_header(resolved: dict[str, Any], first_line: str, which: str) -> str:
    """The text of pcvcc_model.h (`which` = "model": the firmware interface) or pcvcc_sim.h
    ("sim": the simulation header): the folder's model under one fixed name, so that the
    hand-written runtime compiles against any model without a -D flag (an FMU's sources/ are
    rebuilt by tools that pass none)."""
    name = resolved["model"]["name"]
    fixed, target, guard, what = ((MODEL_HEADER, f"{name}_interface.h", "PCVCC_MODEL_H", "the controller's interface")
                                  if which == "model" else
                                  (SIM_HEADER, f"{name}_simulation.h", "PCVCC_SIM_H", "the simulated world"))
    return "\n".join([f"/* {first_line} */",
                      f"/* {fixed}: model '{name}' for the hand-written C of firmware_sim/: {what}. */",
                      f"#ifndef {guard}", f"#define {guard}", "", f'#include "{target}"', "",
                      f"#endif /* {guard} */", ""])
