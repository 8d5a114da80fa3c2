"""The FMU's modelDescription.xml and its C counterpart, both rendered from the resolved JSON.

One function, `fmu_variables`, lays out the FMU's variables (names, value references, types,
causality, units, descriptions, start values) from the resolved model that the generated header
is rendered from (codegen/generate.resolve, <name>_resolved.json). Both files below are rendered
from that layout and nothing else, so the XML and the wrapper cannot disagree:

* ``modelDescription.xml``: FMI 2.0 Co-Simulation, structured variable names (``q[3]``).
* ``pcvcc_fmu_config.h``: value references, sizes, the GUID and the default task, for the
  hand-written wrapper firmware_sim/fmu2.c. It includes the model's <name>_config.h, which holds
  the start values (the task table): the XML takes them from the same resolved data.

The GUID is a hash of the resolved data and the layout, so that the same inputs give the same
GUID and byte-identical files (no dates).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Any
from xml.sax.saxutils import quoteattr

from pcvcc import __version__
from pcvcc.codegen.header import MODEL_HEADER, c_comment, c_double, c_string
from pcvcc.layout import scalar_names
from pcvcc.errors import ConfigError

# Bump when the variable layout or the wrapper's contract changes: it is part of the GUID.
LAYOUT_VERSION = 1
CONFIG_HEADER = "pcvcc_fmu_config.h"
WRAPPER = "fmu2.c"
RUNTIME_SOURCES = ("pcvcc_runtime.c",)   # firmware_sim/'s runtime, shared with the harness
RUNTIME_HEADERS = ("pcvcc_runtime.h",)
DEFAULT_TASK = "ok-straight"
# Communication points and step sizes are matched to whole periods within these fractions of h.
STEP_TOLERANCE = 1e-6   # |H / h - k| for a communication step of k periods
TIME_TOLERANCE = 1e-3   # |t_c / h - k| for the communication point (a master's summed rounding)
LOG_CATEGORIES = (
    ("logStatusWarning", "calls that return fmi2Warning, e.g. a non-finite input was set"),
    ("logStatusDiscard", "doStep returned fmi2Discard: a stopping fault, omega = 0"),
    ("logStatusError", "calls that return fmi2Error: wrong state, NULL pointer, bad argument"),
    ("logEvents", "changes of the fault code at a doStep"),
    ("logCalls", "every FMI call (debug)"),
)
SOLVER_CHOICES = ("the task's", "tracking", "adjust")

# Unit name -> SI base-unit exponents (FMI 2.0 <BaseUnit>); "1" is dimensionless.
SI_UNITS: dict[str, dict[str, int]] = {
    "1": {}, "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m2": {"m": 2}, "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1}, "s": {"s": 1}, "1/s": {"s": -1},
}


@dataclass(frozen=True)
class Block:
    """A run of variables of one kind: `size` entries with consecutive value references.

    Attributes:
        key: the C stem (PCVCC_FMU_VR_<KEY>, PCVCC_FMU_N_<KEY>).
        type: "Real" or "Integer" (each has its own value-reference space, from 0).
        causality, variability, initial: FMI 2.0 attributes ("" leaves initial at its default).
        vr: the first value reference.
        names, units, descriptions: per entry ("" unit for none).
        starts: per entry, or empty when the variable has no start value.
        min, max: per entry bounds ("" for none).
    """

    key: str
    type: str
    causality: str
    variability: str
    initial: str
    vr: int
    names: tuple[str, ...]
    units: tuple[str, ...]
    descriptions: tuple[str, ...]
    starts: tuple[float | int, ...] = ()
    min: tuple[str, ...] = field(default=())
    max: tuple[str, ...] = field(default=())

    @property
    def size(self) -> int:
        return len(self.names)


def model_identifier(resolved: dict[str, Any]) -> str:
    """The FMU's modelIdentifier (also the binary's name): "pcvcc_<model>"."""
    return f"pcvcc_{resolved['model']['name']}"


def default_task(resolved: dict[str, Any]) -> tuple[int, dict[str, Any]]:
    """The 1-based index and entry of the task whose values are the start values: ok-straight
    when the config has it, else the first task."""
    tasks = resolved["tasks"]
    for i, task in enumerate(tasks):
        if task["name"] == DEFAULT_TASK:
            return i + 1, task
    return 1, tasks[0]


def _q_entries(m: int) -> list[tuple[str, str, str]]:
    """(short name, unit, meaning) of each entry of q."""
    out = [("x_sp", "m", "platform position x"), ("y_sp", "m", "platform position y"),
           ("mu", "rad", "platform heading"), ("phi_l", "rad", "left wheel angle"),
           ("phi_r", "rad", "right wheel angle")]
    out += [(f"theta_l[{i + 1}]", "rad", f"left arm joint {i + 1}") for i in range(m)]
    out += [(f"theta_r[{i + 1}]", "rad", f"right arm joint {i + 1}") for i in range(m)]
    return out


def _omega_entries(m: int) -> list[str]:
    return (["phi_l' (left wheel rate)", "phi_r' (right wheel rate)"]
            + [f"theta_l[{i + 1}]' (left arm joint {i + 1} rate)" for i in range(m)]
            + [f"theta_r[{i + 1}]' (right arm joint {i + 1} rate)" for i in range(m)])


def _point_entries() -> list[str]:
    return [f"{hand} hand {axis}" for hand in ("left", "right") for axis in ("x", "y", "z")]


def _port_size(resolved: dict[str, Any], role: str, kind: str, port: str) -> int:
    return next(p["size"] for p in resolved["roles"][role][kind] if p["name"] == port)


def fmu_variables(resolved: dict[str, Any]) -> list[Block]:
    """The FMU's variables of the resolved model, in modelDescription order.

    Raises:
        ConfigError: a parameter has a unit the XML cannot declare, or the step's ports do not
            have the sizes the layout assumes.
    """
    model = resolved["model"]
    m, nq, n = model["m"], model["nq"], model["n_omega"]
    for port, size in (("q", nq), ("r_p", 6), ("dr_p", 6), ("p", model["np"]), ("s", 6)):
        if _port_size(resolved, "step", "inputs", port) != size:
            raise ConfigError(f"the step's input {port!r} has {_port_size(resolved, 'step', 'inputs', port)} "
                              f"entries, the FMU layout {size}", value=port)
    index, task = default_task(resolved)
    faults = resolved["faults"]
    fault_text = ", ".join(f"{v} {k}" for k, v in sorted(faults["bits"].items(), key=lambda kv: kv[1]))
    q_entries = _q_entries(m)
    points = _point_entries()
    params = scalar_names((f["name"], f["size"]) for f in resolved["parameters"])
    p_units, p_desc = [], []
    for f in resolved["parameters"]:
        if f["unit"] not in SI_UNITS:
            raise ConfigError(f"parameter {f['name']} has unit {f['unit']!r}, which the FMU does not define",
                              value=f["unit"], allowed=sorted(SI_UNITS))
        p_units += [f["unit"]] * f["size"]
        p_desc += [f["description"] if f["size"] == 1 else f"{f['description']}, entry {i + 1}"
                   for i in range(f["size"])]
    if len(params) != model["np"]:
        raise ConfigError(f"the parameter layout has {len(params)} entries, np = {model['np']}", value=len(params))
    n_tasks = len(resolved["tasks"])
    task_list = "; ".join(f"{i + 1} = {t['name']}" for i, t in enumerate(resolved["tasks"]))

    real: list[Block] = []
    integer: list[Block] = []

    def add(blocks: list[Block], **kw: Any) -> None:
        vr = sum(b.size for b in blocks)
        blocks.append(Block(vr=vr, **kw))

    add(real, key="Q", type="Real", causality="input", variability="continuous", initial="",
        names=tuple(f"q[{i + 1}]" for i in range(nq)), units=tuple(u for _, u, _ in q_entries),
        descriptions=tuple(f"measured configuration: {name}, {text}" for name, _, text in q_entries),
        starts=tuple(task["q0"]))
    add(real, key="R_P", type="Real", causality="input", variability="continuous", initial="",
        names=tuple(f"r_p[{i + 1}]" for i in range(6)), units=("m",) * 6,
        descriptions=tuple(f"desired point, {p} (used when task = 0)" for p in points), starts=(0.0,) * 6)
    add(real, key="DR_P", type="Real", causality="input", variability="continuous", initial="",
        names=tuple(f"dr_p[{i + 1}]" for i in range(6)), units=("m/s",) * 6,
        descriptions=tuple(f"desired point's rate, {p} (used when task = 0)" for p in points),
        starts=(0.0,) * 6)
    add(real, key="P", type="Real", causality="parameter", variability="tunable", initial="",
        names=tuple(params), units=tuple(p_units), descriptions=tuple(p_desc),
        starts=tuple(task["params"]["pcvcc"]))
    add(real, key="OMEGA", type="Real", causality="output", variability="discrete", initial="",
        names=tuple(f"omega[{i + 1}]" for i in range(n)), units=("rad/s",) * n,
        descriptions=tuple(f"commanded velocity, {e}, held until the next communication point"
                           for e in _omega_entries(m)))
    add(real, key="TRACK_ERR", type="Real", causality="output", variability="discrete", initial="",
        names=("track_err",), units=("m",),
        descriptions=("tracking error |r_p - r| of the last controller step (the step's own kinematics)",))
    add(real, key="S", type="Real", causality="local", variability="discrete", initial="",
        names=tuple(f"s[{i + 1}]" for i in range(6)), units=("m/s",) * 6,
        descriptions=tuple(f"solver state s the next controller step starts from, entry {i + 1}"
                           for i in range(6)))

    add(integer, key="SEQ", type="Integer", causality="input", variability="discrete", initial="",
        names=("seq",), units=("",),
        descriptions=("measurement sequence counter: change it whenever q is fresh; a value unchanged "
                      "since the previous doStep counts as a stale sensor",), starts=(1,))
    add(integer, key="TASK", type="Integer", causality="parameter", variability="fixed", initial="",
        names=("task",), units=("",),
        descriptions=(f"desired path: 0 = the r_p, dr_p inputs; {task_list} (the task's generated path)",),
        starts=(index,), min=("0",), max=(str(n_tasks),))
    add(integer, key="SOLVER", type="Integer", causality="parameter", variability="fixed", initial="",
        names=("solver",), units=("",),
        descriptions=("controller step: 0 = the task's (tracking for task = 0), 1 = tracking (Eq. 27), "
                      "2 = adjust (Eq. 37)",), starts=(0,), min=("0",), max=(str(len(SOLVER_CHOICES) - 1),))
    add(integer, key="FAULT", type="Integer", causality="output", variability="discrete", initial="",
        names=("fault",), units=("",),
        descriptions=(f"fault bits of the last controller step ({fault_text}; 0 when healthy); "
                      f"bits {faults['stopping']} stop the robot",))
    add(integer, key="ACTIVE", type="Integer", causality="output", variability="discrete", initial="",
        names=tuple(f"active[{i + 1}]" for i in range(n)), units=("",) * n,
        descriptions=tuple(f"+1 / -1 where omega[{i + 1}] sits on its upper / lower bound, 0 inside"
                           for i in range(n)), min=("-1",) * n, max=("1",) * n)
    return real + integer


def fmu_guid(resolved: dict[str, Any]) -> str:
    """A GUID that is a hash of the resolved model and the FMU layout: same inputs, same GUID."""
    data = dict(layout_version=LAYOUT_VERSION, resolved=resolved,
                variables=[asdict(b) for b in fmu_variables(resolved)])
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    return "{" + "-".join((digest[0:8], digest[8:12], digest[12:16], digest[16:20], digest[20:32])) + "}"


def source_files(resolved: dict[str, Any]) -> list[str]:
    """The C files compiled into the FMU's binary, as listed in <SourceFiles>: the generated
    controller and paths (the plant is the master's business), the runtime and the wrapper."""
    name = resolved["model"]["name"]
    return [f"{name}_controller.c", f"{name}_paths.c", *RUNTIME_SOURCES, WRAPPER]


def header_files(resolved: dict[str, Any]) -> list[str]:
    """The headers that sources/ also holds: the model's generated ones, the runtime's and
    CONFIG_HEADER."""
    name = resolved["model"]["name"]
    return sorted(list(resolved["headers"]) + [f"{name}_config.h", MODEL_HEADER, *RUNTIME_HEADERS, CONFIG_HEADER])


def hand_written_files() -> tuple[str, ...]:
    """The files of sources/ that come from firmware_sim/ as they are."""
    return (WRAPPER, *RUNTIME_SOURCES, *RUNTIME_HEADERS)


# --------------------------------------------------------------------------------------------
# modelDescription.xml


def _xml_number(x: float | int, kind: str) -> str:
    return str(int(x)) if kind == "Integer" else c_double(x)


def render_model_description(resolved: dict[str, Any]) -> str:
    """The text of modelDescription.xml (FMI 2.0 Co-Simulation) for a resolved model."""
    blocks = fmu_variables(resolved)
    model = resolved["model"]
    gen = resolved["generator"]
    ident = model_identifier(resolved)
    _, task = default_task(resolved)
    names = [n for b in blocks for n in b.names]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ConfigError(f"FMU variable names are not unique: {', '.join(dup)}", value=dup)
    a = quoteattr
    description = (f"PCVCC velocity controller of model {model['name']!r} (DNN solver), one controller "
                   f"step per period h = {model['period_s']:g} s")
    tool = f"pcvcc {gen['pcvcc']} (CasADi {gen['casadi']}, Pinocchio {gen['pinocchio']})"
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f"<!-- {resolved['_generated']} -->",
           "<fmiModelDescription",
           '  fmiVersion="2.0"',
           f"  modelName={a(ident)}",
           f"  guid={a(fmu_guid(resolved))}",
           f"  description={a(description)}",
           f"  generationTool={a(tool)}",
           f"  version={a(__version__)}",
           '  license="BSD-3-Clause"',
           '  variableNamingConvention="structured"',
           '  numberOfEventIndicators="0">',
           "  <CoSimulation",
           f"    modelIdentifier={a(ident)}",
           '    needsExecutionTool="false"',
           '    canHandleVariableCommunicationStepSize="true"',
           '    canInterpolateInputs="false"',
           '    maxOutputDerivativeOrder="0"',
           '    canRunAsynchronuously="false"',
           '    canBeInstantiatedOnlyOncePerProcess="false"',
           '    canNotUseMemoryManagementFunctions="false"',
           '    canGetAndSetFMUstate="true"',
           '    canSerializeFMUstate="true"',
           '    providesDirectionalDerivative="false">',
           "    <SourceFiles>"]
    out += [f"      <File name={a(f)}/>" for f in source_files(resolved)]
    out += ["    </SourceFiles>", "  </CoSimulation>", "  <UnitDefinitions>"]
    used = sorted({u for b in blocks for u in b.units if u})
    for unit in used:
        exps = " ".join(f"{k}={a(str(v))}" for k, v in sorted(SI_UNITS[unit].items()))
        out.append(f"    <Unit name={a(unit)}><BaseUnit{' ' + exps if exps else ''}/></Unit>")
    out += ["  </UnitDefinitions>", "  <LogCategories>"]
    out += [f"    <Category name={a(n)} description={a(d)}/>" for n, d in LOG_CATEGORIES]
    out += ["  </LogCategories>",
            f"  <DefaultExperiment startTime=\"0.0\" stopTime={a(c_double(task['duration']))} "
            f"stepSize={a(c_double(model['period_s']))}/>",
            "  <ModelVariables>"]
    index = 0
    outputs: list[int] = []
    for b in blocks:
        for i in range(b.size):
            index += 1
            attrs = [f"name={a(b.names[i])}", f"valueReference=\"{b.vr + i}\"",
                     f"description={a(b.descriptions[i])}", f"causality=\"{b.causality}\"",
                     f"variability=\"{b.variability}\""]
            if b.initial:
                attrs.append(f"initial=\"{b.initial}\"")
            inner = []
            if b.units[i]:
                inner.append(f"unit={a(b.units[i])}")
            if b.min:
                inner.append(f"min={a(b.min[i])}")
            if b.max:
                inner.append(f"max={a(b.max[i])}")
            if b.starts:
                inner.append(f"start={a(_xml_number(b.starts[i], b.type))}")
            out.append(f"    <!-- {index} -->")
            out.append(f"    <ScalarVariable {' '.join(attrs)}>")
            out.append(f"      <{b.type}{' ' + ' '.join(inner) if inner else ''}/>")
            out.append("    </ScalarVariable>")
            if b.causality == "output":
                outputs.append(index)
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f"      <Unknown index=\"{i}\"/>" for i in outputs]
    out += ["    </Outputs>", "    <InitialUnknowns>"]
    out += [f"      <Unknown index=\"{i}\"/>" for i in outputs]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


# --------------------------------------------------------------------------------------------
# pcvcc_fmu_config.h


def render_fmu_header(resolved: dict[str, Any]) -> str:
    """The text of pcvcc_fmu_config.h: what fmu2.c needs of the XML, from the same layout."""
    blocks = fmu_variables(resolved)
    model = resolved["model"]
    name = model["name"]
    index, task = default_task(resolved)
    real = [b for b in blocks if b.type == "Real"]
    integer = [b for b in blocks if b.type == "Integer"]

    def define(key: str, value: str, comment: str = "") -> str:
        text = f"#define {key} {value}"
        return f"{text.ljust(48)} /* {c_comment(comment)} */" if comment else text

    out = [f"/* {resolved['_generated']} */",
           f"/* {CONFIG_HEADER}: the FMU's variables (value references and sizes), GUID and defaults for",
           f" * firmware_sim/{WRAPPER}, rendered with modelDescription.xml from {name}_resolved.json. */",
           "#ifndef PCVCC_FMU_CONFIG_H", "#define PCVCC_FMU_CONFIG_H", "",
           f"#include {c_string(f'{name}_config.h')}", "",
           define("PCVCC_FMU_MODEL_IDENTIFIER", c_string(model_identifier(resolved))),
           define("PCVCC_FMU_GUID", c_string(fmu_guid(resolved))),
           define("PCVCC_FMU_DEFAULT_TASK", str(index), f"1-based: {task['name']}, whose values are the starts"),
           define("PCVCC_FMU_N_SOLVER_CHOICES", str(len(SOLVER_CHOICES)), ", ".join(SOLVER_CHOICES)),
           define("PCVCC_FMU_SCHEME_PCVCC", str(resolved["schemes"].index("pcvcc")),
                  "the task table's parameter vector the starts are"),
           define("PCVCC_FMU_SOLVER_TRACKING", str(resolved["solvers"].index("tracking")), "index into the steps"),
           define("PCVCC_FMU_SOLVER_ADJUST", str(resolved["solvers"].index("adjust"))),
           define("PCVCC_FMU_STEP_TOLERANCE", c_double(STEP_TOLERANCE), "|H / h - k| allowed [periods]"),
           define("PCVCC_FMU_TIME_TOLERANCE", c_double(TIME_TOLERANCE),
                  "|t_c / h - k| allowed at a communication point [periods]"),
           "", "/* Real value references: each block's first one and its size */"]
    for b in real:
        out.append(define(f"PCVCC_FMU_VR_{b.key}", str(b.vr), f"{b.names[0]}.. ({b.causality})"))
        out.append(define(f"PCVCC_FMU_N_{b.key}", str(b.size)))
    out.append(define("PCVCC_FMU_N_REAL", str(sum(b.size for b in real))))
    out += ["", "/* Integer value references */"]
    for b in integer:
        out.append(define(f"PCVCC_FMU_VR_{b.key}", str(b.vr), f"{b.names[0]}.. ({b.causality})"))
        out.append(define(f"PCVCC_FMU_N_{b.key}", str(b.size)))
    out.append(define("PCVCC_FMU_N_INTEGER", str(sum(b.size for b in integer))))
    for kind, group in (("real", real), ("integer", integer)):
        names = [c_string(n) for b in group for n in b.names]
        out += ["", f"/* Variable names by {kind.capitalize()} value reference, for messages */",
                f"static const char *const pcvcc_fmu_{kind}_names[{len(names)}] = {{"]
        out += [f"  {n}," for n in names]
        out.append("};")
    out += ["", "/* Log categories of modelDescription.xml, in its order */",
            f"#define PCVCC_FMU_N_CATEGORIES {len(LOG_CATEGORIES)}",
            "static const char *const pcvcc_fmu_categories[PCVCC_FMU_N_CATEGORIES] = {"]
    out += [f"  {c_string(n)}," for n, _ in LOG_CATEGORIES]
    out += ["};", "", "#endif /* PCVCC_FMU_CONFIG_H */", ""]
    return "\n".join(out)
