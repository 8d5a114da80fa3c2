"""The generated config header <name>_config.h, rendered from the resolved config alone.

Everything the header says comes from the resolved JSON written next to it, so that the two can
never disagree: dimensions, period, parameter layout, the interfaces of the function roles, work
sizes, log columns and the task table. Its last section maps the model's names onto the
model-independent PCVCC_* names that the hand-written harness is written against.
"""

from __future__ import annotations

import math
from typing import Any

WORD = 100  # wrap long initialisers near this column
MODEL_HEADER = "pcvcc_model.h"  # every generated folder's entry header, under one fixed name


def c_double(x: float) -> str:
    """A C double literal that reads back as exactly `x` (Python's shortest round-trip repr)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write {x!r} as a C constant")
    text = repr(x)
    return text if ("." in text or "e" in text) else text + ".0"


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


def render_config_header(resolved: dict[str, Any], first_line: str) -> str:
    """The text of <name>_config.h for a resolved config (see generate.resolve)."""
    model = resolved["model"]
    name = model["name"]
    P = f"PCVCC_{name.upper()}_"
    roles = resolved["roles"]
    functions = resolved["functions"]
    out = [f"/* {first_line} */",
           f"/* {name}_config.h: dimensions, period, parameter layout, interfaces, work sizes and",
           f" * tasks of model '{name}', rendered from {name}_resolved.json. */",
           f"#ifndef {P}CONFIG_H", f"#define {P}CONFIG_H", ""]
    out += [f'#include "{header}"' for header in resolved["headers"]]
    gen = resolved["generator"]
    out += ["", "/* Provenance */",
            _define(f"{P}NAME", c_string(name)),
            _define(f"{P}PCVCC_VERSION", c_string(gen["pcvcc"])),
            _define(f"{P}CASADI_VERSION", c_string(gen["casadi"])),
            _define(f"{P}PINOCCHIO_VERSION", c_string(gen["pinocchio"])),
            "", "/* Dimensions */",
            _define(f"{P}M", str(model["m"]), "joints per arm"),
            _define(f"{P}NQ", str(model["nq"]), "configuration q = (x_sp, y_sp, mu, phi_l, phi_r, theta_l, theta_r)"),
            _define(f"{P}N_OMEGA", str(model["n_omega"]), "controlled velocities (phi_l', phi_r', theta_l', theta_r')"),
            _define(f"{P}NP", str(model["np"]), "controller parameter vector p"),
            "", "/* Timing: the steps and the plant are generated for this period */",
            _define(f"{P}RATE_HZ", c_double(model["rate_hz"]), "control rate [Hz]"),
            _define(f"{P}PERIOD", c_double(model["period_s"]), "control period h = 1 / rate [s]"),
            _define(f"{P}PLANT_SUBSTEPS", str(model["plant_substeps"]), "RK4 steps per period in the plant step"),
            "", "/* Parameter layout: offset into p and size of each field */"]
    for field in resolved["parameters"]:
        key = f"{P}P_{field['name'].upper()}"
        out.append(_define(key, str(field["offset"]), f"[{field['unit']}] {field['description']}"))
        out.append(_define(f"{key}_SIZE", str(field["size"])))

    out += ["", "/* Interfaces: each role's functions share these input/output indices and sizes */"]
    for key in sorted(roles):
        role = roles[key]
        R = f"{P}{key.upper()}_"
        out.append(f"/* {key}: {', '.join(role['functions'].values())} */")
        out.append(_define(f"{R}N_IN", str(len(role["inputs"]))))
        out.append(_define(f"{R}N_OUT", str(len(role["outputs"]))))
        out.append(_define(f"{R}N_IN_REALS", str(sum(p["size"] for p in role["inputs"])), "all inputs' entries"))
        out.append(_define(f"{R}N_OUT_REALS", str(sum(p["size"] for p in role["outputs"])), "all outputs' entries"))
        for kind, ports in (("IN", role["inputs"]), ("OUT", role["outputs"])):
            for index, port in enumerate(ports):
                out.append(_define(f"{R}{kind}_{port['name'].upper()}", str(index)))
                out.append(_define(f"{R}{kind}_{port['name'].upper()}_SIZE", str(port["size"])))

    out += ["", "/* Work per call (CasADi sz_arg, sz_res, sz_iw, sz_w): callers pass arrays this large */"]
    for fname in sorted(functions):
        fn = functions[fname]
        F = f"PCVCC_{fname.upper()}_"
        out.append(f"/* {fname}: {fn['n_operations']} operations ({fn['n_instructions']} SX instructions) */")
        for sz in ("sz_arg", "sz_res", "sz_iw", "sz_w"):
            out.append(_define(F + sz.upper(), str(fn[sz])))
        out.append(_define(F + "WORK_BYTES",
                           f"({fn['sz_arg']} * sizeof(const casadi_real *) + {fn['sz_res']} * sizeof(casadi_real *)"
                           f" + {fn['sz_iw']} * sizeof(casadi_int) + {fn['sz_w']} * sizeof(casadi_real))"))
    out.append("/* The largest over all functions, and at least 1 so that each can size a C array */")
    for sz in ("sz_arg", "sz_res", "sz_iw", "sz_w"):
        out.append(_define(f"{P}MAX_{sz.upper()}", str(max([1] + [fn[sz] for fn in functions.values()]))))

    faults = resolved["faults"]
    by_bit = sorted(faults["bits"].items(), key=lambda kv: kv[1])
    out += ["", "/* Fault bits of the step's `fault` output (pcvcc/controller/step.py) */"]
    out += [_define(f"{P}FAULT_{k.upper()}", str(v)) for k, v in by_bit]
    out.append(_define(f"{P}FAULT_STOPPING", str(faults["stopping"]), "bits that stop the robot (omega = 0)"))
    out.append(_define(f"{P}N_FAULTS", str(len(by_bit))))
    out += ["/* Each fault bit in words, for messages, in bit order */",
            f"typedef struct {{ int bit; const char *words; }} {name}_fault_name;",
            f"static const {name}_fault_name {name}_fault_names[{P}N_FAULTS] = {{"]
    out += [f"  {{{P}FAULT_{k.upper()}, {c_string(faults['words'][k])}}}," for k, _ in by_bit]
    out.append("};")

    columns = resolved["log"]["columns"]
    out += ["", "/* Log: one CSV row per control instant, these columns */",
            _define(f"{P}LOG_N_COLUMNS", str(len(columns))),
            f"#define {P}LOG_HEADER \\"]
    for i in range(0, len(columns), 8):
        chunk = ",".join(columns[i:i + 8]) + ("," if i + 8 < len(columns) else "")
        out.append(f"  {c_string(chunk)}" + (" \\" if i + 8 < len(columns) else ""))

    tasks = resolved["tasks"]
    schemes, solvers = resolved["schemes"], resolved["solvers"]
    out += ["", "/* Tasks */",
            _define(f"{P}N_TASKS", str(len(tasks))),
            _define(f"{P}N_SCHEMES", str(len(schemes))),
            _define(f"{P}MAX_STEPS", str(max(t["steps"] for t in tasks)), "longest task, in periods")]
    out += [_define(f"{P}SCHEME_{s.upper().replace('-', '_')}", str(i)) for i, s in enumerate(schemes)]
    out += [_define(f"{P}SOLVER_{s.upper()}", str(i)) for i, s in enumerate(solvers)]
    out += ["",
            f"typedef int (*{name}_function)(const casadi_real **arg, casadi_real **res, casadi_int *iw,",
            f"{' ' * len(f'typedef int (*{name}_function)(')}casadi_real *w, int mem);",
            "",
            "typedef struct {",
            "  const char *name;",
            f"  int solver;                    /* {P}SOLVER_* */",
            "  double duration;               /* [s] */",
            "  long steps;                    /* periods in duration: round(duration / h) */",
            f"  double q0[{P}NQ];             /* nq: initial configuration */",
            "  double r0[6];                  /* 6: both hands' start points r(q0), where the path starts [m] */",
            f"  double p[{P}N_SCHEMES][{P}NP]; /* schemes x np: parameter vector per scheme */",
            f"  {name}_function path;         /* r_p(t), r_p'(t) of this task */",
            "  const char *path_name;",
            f"}} {name}_task;",
            "",
            f"static const char *const {name}_scheme_names[{P}N_SCHEMES] = {{"
            + ", ".join(c_string(s) for s in schemes) + "};",
            f"static const char *const {name}_solver_names[{len(solvers)}] = {{"
            + ", ".join(c_string(s) for s in solvers) + "};",
            f"/* The controller step of each solver, indexed by {P}SOLVER_* */",
            f"static const {name}_function {name}_step_functions[{len(solvers)}] = {{"
            + ", ".join(roles["step"]["functions"][s] for s in solvers) + "};",
            "",
            f"static const {name}_task {name}_tasks[{P}N_TASKS] = {{"]
    for t in tasks:
        out.append(f"  {{ /* {c_comment(t['description'])} */")
        out.append(f"    {c_string(t['name'])}, {P}SOLVER_{t['solver'].upper()}, {c_double(t['duration'])}, "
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
    block = resolved["controller_block"]
    n_w = sum(f["size"] for f in world)
    out += ["", "/* Plants: the config's plant table, for the harness's simulated world (firmware_sim/pcvcc_world.c).",
            " * w is each plant's data vector (pcvcc/tasks/world.py), ctl what the law is told: it replaces the",
            f" * block of p at {P}P_CTL. */",
            _define(f"{P}N_PLANTS", str(len(plants))),
            _define(f"{P}MAX_PLANT_DELAY", str(max(pl["delay"] for pl in plants)), "longest measurement delay [periods]"),
            _define(f"{P}P_CTL", str(block["offset"]), "the controller settings' offset in p"),
            _define(f"{P}P_CTL_SIZE", str(block["size"])),
            _define(f"{P}N_W", str(n_w), "a plant's data vector w")]
    for f in world:
        out.append(_define(f"{P}W_{f['name'].upper()}", str(f["offset"]), f"[{f['unit']}] {f['description']}"))
        out.append(_define(f"{P}W_{f['name'].upper()}_SIZE", str(f["size"])))
    out += [_define(f"{P}MEM_SIZE", str(sum(f["size"] for f in resolved["memory"])),
                    "the step's memory (pcvcc/controller/memory.py), zeros at the start"),
            "",
            "typedef struct {",
            "  const char *name;",
            "  const char *description;",
            "  int delay;                     /* the reading is this many periods old */",
            "  unsigned long long seed;       /* of the noise generator */",
            f"  double w[{P}N_W];              /* the plant's data */",
            f"  double ctl[{P}P_CTL_SIZE];     /* what the law is told: p's block at {P}P_CTL */",
            f"}} {name}_plant;",
            "",
            f"static const {name}_plant {name}_plants[{P}N_PLANTS] = {{"]
    for pl in plants:
        out.append(f"  {{ {c_string(pl['name'])}, {c_string(pl['description'])}, {pl['delay']}, {pl['seed']}ULL,")
        out.append("    { /* w */")
        out += _wrap([c_double(v) for v in pl["world"]], "      ")
        out.append("    },")
        out.append("    { /* ctl */")
        out += _wrap([c_double(v) for v in pl["controller"]], "      ")
        out.append("    },")
        out.append("  },")
    out.append("};")

    out += ["", "/* Model-independent names for the hand-written harness (firmware_sim/), which is",
            " * compiled against one model at a time. */"]
    alias = [("PCVCC_MODEL_NAME", f"{P}NAME"), ("PCVCC_PERIOD", f"{P}PERIOD"),
             ("PCVCC_RATE_HZ", f"{P}RATE_HZ"), ("PCVCC_N_TASKS", f"{P}N_TASKS"),
             ("PCVCC_N_SCHEMES", f"{P}N_SCHEMES"), ("PCVCC_MAX_STEPS", f"{P}MAX_STEPS"),
             ("PCVCC_LOG_N_COLUMNS", f"{P}LOG_N_COLUMNS"), ("PCVCC_LOG_HEADER", f"{P}LOG_HEADER"),
             ("PCVCC_N_PLANTS", f"{P}N_PLANTS"), ("PCVCC_MAX_PLANT_DELAY", f"{P}MAX_PLANT_DELAY"),
             ("PCVCC_P_CTL", f"{P}P_CTL"), ("PCVCC_P_CTL_SIZE", f"{P}P_CTL_SIZE"), ("PCVCC_N_W", f"{P}N_W"),
             ("PCVCC_MEM_SIZE", f"{P}MEM_SIZE")]
    alias += [(f"PCVCC_W_{f['name'].upper()}{s}", f"{P}W_{f['name'].upper()}{s}") for f in resolved["world"]
              for s in ("", "_SIZE")]
    alias += [(f"PCVCC_MAX_{sz}", f"{P}MAX_{sz}") for sz in ("SZ_ARG", "SZ_RES", "SZ_IW", "SZ_W")]
    alias += [(f"PCVCC_FAULT_{k.upper()}", f"{P}FAULT_{k.upper()}") for k in sorted(faults["bits"])]
    alias += [("PCVCC_FAULT_STOPPING", f"{P}FAULT_STOPPING"), ("PCVCC_N_FAULTS", f"{P}N_FAULTS")]
    for key in sorted(roles):
        role = roles[key]
        R = f"{key.upper()}_"
        alias += [(f"PCVCC_{R}N_IN", f"{P}{R}N_IN"), (f"PCVCC_{R}N_OUT", f"{P}{R}N_OUT"),
                  (f"PCVCC_{R}N_IN_REALS", f"{P}{R}N_IN_REALS"), (f"PCVCC_{R}N_OUT_REALS", f"{P}{R}N_OUT_REALS")]
        for kind, ports in (("IN", role["inputs"]), ("OUT", role["outputs"])):
            for port in ports:
                m = f"{R}{kind}_{port['name'].upper()}"
                alias += [(f"PCVCC_{m}", f"{P}{m}"), (f"PCVCC_{m}_SIZE", f"{P}{m}_SIZE")]
    alias += [("pcvcc_function", f"{name}_function"), ("pcvcc_task", f"{name}_task"),
              ("pcvcc_tasks", f"{name}_tasks"), ("pcvcc_scheme_names", f"{name}_scheme_names"),
              ("pcvcc_solver_names", f"{name}_solver_names"), ("pcvcc_fault_name", f"{name}_fault_name"),
              ("pcvcc_fault_names", f"{name}_fault_names"), ("pcvcc_plant_spec", f"{name}_plant"),
              ("pcvcc_plants", f"{name}_plants"),
              ("pcvcc_step_functions", f"{name}_step_functions")]
    for key in ("plant", "sense", "measure"):
        alias.append((f"pcvcc_{key}", next(iter(roles[key]["functions"].values()))))
    out += [_define(a, b) for a, b in alias]
    out += ["", f"#endif /* {P}CONFIG_H */", ""]
    return "\n".join(out)


def render_model_header(resolved: dict[str, Any], first_line: str) -> str:
    """The text of pcvcc_model.h: the folder's model under the one name that the hand-written
    runtime includes, so that it compiles against any model without a -D flag (an FMU's
    sources/ are rebuilt by tools that pass none)."""
    name = resolved["model"]["name"]
    return "\n".join([f"/* {first_line} */",
                      f"/* {MODEL_HEADER}: model '{name}' for the hand-written C of firmware_sim/. */",
                      "#ifndef PCVCC_MODEL_H", "#define PCVCC_MODEL_H", "", f'#include "{name}_config.h"', "",
                      "#endif /* PCVCC_MODEL_H */", ""])
