"""The FMU wrapper's pcvcc_fmu_config.h, rendered from the variable layout (codegen/fmu_layout.py).

It is data only: the variable table as an X-macro list (one row per value reference, so the
hand-written core firmware_sim/fmu/pcvcc_fmu.c expands it into its own table and no type crosses the
generated boundary), the GUID, the log categories and the enumeration values the core needs. It
includes the model's simulation header (pcvcc_sim.h), whose task table holds the start values the XML's
come from.
"""

from __future__ import annotations

from typing import Any

from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen.header import c_comment, c_double, c_string

CONFIG_HEADER = "pcvcc_fmu_config.h"


def _define(key: str, value: str, comment: str = "") -> str:
    text = f"#define {key} {value}"
    return f"{text.ljust(48)} /* {c_comment(comment)} */" if comment else text


def _range(v: fl.Variable, types: dict[str, fl.EnumType]) -> tuple[int, int, int, str]:
    """(has_range, min, max, allowed in words) of a settable Integer or Enumeration."""
    if v.type == "Real" or v.access in ("OUTPUT", "LOCAL", "INDEPENDENT") or v.min is None:
        return 0, 0, 0, ""
    if v.type == "Enumeration":
        return 1, v.min, v.max, types[v.declared_type].allowed()
    if v.max is None:
        return 1, v.min, 2 ** 31 - 1, f">= {v.min}"
    return 1, v.min, v.max, f"{v.min}..{v.max}"


def render_fmu_header(resolved: dict[str, Any], fmi: int = 2) -> str:
    """The text of pcvcc_fmu_config.h for FMI version `fmi`."""
    variables = fl.fmu_variables(resolved, fmi)
    types = {t.name: t for t in fl.fmu_types(resolved)}
    model = resolved["model"]
    name = model["name"]
    index, task = fl.default_task(resolved)
    keys = [key for key, _, _ in fl.LOG_CATEGORIES]

    def mask(names: tuple[str, ...]) -> str:
        return " | ".join(f"(1u << PCVCC_FMU_CAT_{key})" for key, cat, _ in fl.LOG_CATEGORIES if cat in names)

    def item(type_name: str, item_name: str) -> int:
        return next(i.value for i in types[type_name].items if i.name == item_name)

    out = [f"/* {resolved['_generated']} */",
           f"/* {CONFIG_HEADER}: the FMI {fmi}.0 FMU's variables, GUID, log categories and enumeration values for",
           " * the wrapper (firmware_sim/fmu/pcvcc_fmu.c), rendered with modelDescription.xml from",
           f" * {name}_resolved.json. Data only; it is included through pcvcc_fmu.h. */",
           "#ifndef PCVCC_FMU_CONFIG_H", "#define PCVCC_FMU_CONFIG_H", "",
           f"#include {c_string('pcvcc_sim.h')}", "",
           _define("PCVCC_FMU_FMI_VERSION", str(fmi)),
           _define("PCVCC_FMU_MODEL_IDENTIFIER", c_string(fl.model_identifier(resolved))),
           _define("PCVCC_FMU_GUID", c_string(fl.fmu_guid(resolved, fmi)), "FMI 3.0: the instantiation token"),
           _define("PCVCC_FMU_DEFAULT_TASK", str(index), f"1-based: {task['name']}, whose values are the starts"),
           _define("PCVCC_FMU_TASK_START", str(fl.task_start(resolved)), "the parameter task's start value"),
           _define("PCVCC_FMU_SCHEME_PCVCC", str(resolved["schemes"].index("pcvcc")),
                   "the task table's parameter vector the starts are"),
           _define("PCVCC_FMU_STEP_TRACKING", str(resolved["solvers"].index("tracking")), "index into the steps"),
           _define("PCVCC_FMU_STEP_ADJUST", str(resolved["solvers"].index("adjust"))),
           _define("PCVCC_FMU_SOLVER_TRACKING", str(item("Solver", "tracking")), "values of the solver parameter"),
           _define("PCVCC_FMU_SOLVER_ADJUST", str(item("Solver", "adjust"))),
           _define("PCVCC_FMU_ON_FAULT_END", str(item("OnFault", "end")), "the on_fault parameter's value for end"),
           _define("PCVCC_FMU_OUTPUT_HOLD_STEP", str(item("OutputHold", "step")),
                   "the output_hold parameter's value for step"),
           _define("PCVCC_FMU_OUTPUT_HOLD_POINT", str(item("OutputHold", "point")),
                   "the output_hold parameter's value for point"),
           _define("PCVCC_FMU_TIME_TOLERANCE", c_double(fl.TIME_TOLERANCE),
                   "a sample instant this close to a communication point is at it [periods]"),
           _define("PCVCC_FMU_GRID_PERIODS", c_double(float(fl.GRID_PERIODS)),
                   "the period grid is exact up to this many periods"),
           "", "/* Log categories of modelDescription.xml, in its order, and the ones loggingOn enables */",
           _define("PCVCC_FMU_N_CATEGORIES", str(len(keys)))]
    out += [_define(f"PCVCC_FMU_CAT_{key}", str(i)) for i, key in enumerate(keys)]
    out += [_define("PCVCC_FMU_CATEGORIES_LOGGING_ON", f"({mask(fl.logging_on_categories(fmi))})",
                    "what instantiation with loggingOn enables (without: none)"),
            "static const char *const pcvcc_fmu_categories[PCVCC_FMU_N_CATEGORIES] = {"]
    out += [f"  {c_string(cat)}," for _, cat, _ in fl.LOG_CATEGORIES]
    out += ["};", "",
            "/* The first value reference and the entries of each of the wrapper's fields (p: its first parameter) */"]
    seen: dict[str, list[fl.Variable]] = {}
    for v in variables:
        seen.setdefault(v.target, []).append(v)
    for target, group in seen.items():
        out.append(_define(f"PCVCC_FMU_VR_{target}", str(group[0].vr), group[0].name))
        out.append(_define(f"PCVCC_FMU_N_{target}", str(sum(v.count for v in group)), "entries"))
    out += ["", "/* The variables by value reference: X(name, type, field, offset, count, access, has_range, min, max,",
            " * allowed values in words) */",
            _define("PCVCC_FMU_N_VARIABLES", str(len(variables))),
            "#define PCVCC_FMU_VARIABLES(X) \\"]
    for v in variables:
        has, lo, hi, allowed = _range(v, types)
        out.append(f"  X({c_string(v.name)}, {v.type.upper()}, {v.target}, {v.offset}, {v.count}, {v.access}, "
                   f"{has}, {lo}, {hi}, {c_string(allowed)}) \\")
    out += ["", "#endif /* PCVCC_FMU_CONFIG_H */", ""]
    return "\n".join(out)
