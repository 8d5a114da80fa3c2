"""The FMU's variables and types, for FMI 2.0 and FMI 3.0, laid out from the resolved model alone.

`fmu_variables` is the one place that says which variables the FMU has: names, value
references, types, causality, units, descriptions, start values and where the wrapper keeps
each one (`target`, `offset`). Everything about them is rendered from it and nothing else:
modelDescription.xml (codegen/fmu_xml.py), the wrapper's pcvcc_fmu_config.h
(codegen/fmu_header.py) and documentation/index.html (codegen/fmu_doc.py), so the XML, the C and
the documentation cannot disagree. Start values come from the resolved data the generated task
table is rendered from (<name>_resolved.json).

The two versions hold the same variables in the same order. FMI 2.0 has scalars only (`q[3]`);
FMI 3.0 keeps each vector as one array variable (`q`, 17 entries) and adds the independent
variable `time` it requires (FMI 3.0 2.4.7.4). Value references are the variables' positions
and unique across types in both (FMI 2.0 asks uniqueness per type only), so the wrapper finds a
variable by indexing one table.
"""

from __future__ import annotations

import hashlib
import json
import uuid
from dataclasses import asdict, dataclass
from typing import Any

from pcvcc.codegen.contract import Parameter, Resolved, Task
from pcvcc.controller.params import BIG
from pcvcc.errors import ConfigError
from pcvcc.layout import scalar_names

FMI_VERSIONS = (2, 3)
# Bump when the variable layout or the wrapper's contract changes: it is part of the GUID.
LAYOUT_VERSION = 3
DEFAULT_TASK = "ok-straight"   # whose start pose, parameters and duration are the FMU's defaults
# A sample instant within this fraction of a period of a communication point counts as at it (a
# master's rounding of its time, fmpy's t0 + n H or a sum of steps, is far below it).
TIME_TOLERANCE = 1e-3
# The period grid t = k h is exact up to 2^52 periods (k + 0.5 is still a double apart from k).
GRID_PERIODS = 2 ** 52

# Log categories (FMI 2.0 2.2.4, FMI 3.0 2.4.5: the standard names where one applies) and the key
# the wrapper knows each by.
LOG_CATEGORIES = (
    ("WARNING", "logStatusWarning", "calls that return a warning: a non-finite value set, a stopping fault "
                                    "beginning with on_fault = continue"),
    ("DISCARD", "logStatusDiscard", "calls that return fmi2Discard: the run ended by a stopping fault "
                                    "(on_fault = end), a status the FMU does not provide"),
    ("ERROR", "logStatusError", "calls that return an error: wrong state, NULL pointer, bad argument"),
    ("EVENTS", "logEvents", "at a sample instant: the fault code changed, seq armed the stale check, "
                            "the FMU ended the run"),
    ("CALLS", "logCalls", "every FMI call (debug)"),
)



def logging_on_categories(fmi: int) -> tuple[str, ...]:
    """The categories instantiation enables with loggingOn true (with false, none: FMI 2.0.3 2.1.5,
    FMI 3.0 2.3.1 "the logMessage callback function must not be called"). FMI 3.0 says all of them;
    FMI 2.0 leaves the set to the FMU, and pcvcc's leaves out logCalls, which logs every call."""
    names = tuple(name for _, name, _ in LOG_CATEGORIES)
    return names if fmi == 3 else tuple(n for n in names if n != "logCalls")

# Unit name -> SI base-unit exponents (<BaseUnit>); "1" is dimensionless.
SI_UNITS: dict[str, dict[str, int]] = {
    "1": {}, "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "m2": {"m": 2}, "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2}, "s": {"s": 1}, "1/s": {"s": -1},
    "s/rad": {"s": 1, "rad": -1},
}
# The FMI 3.0 element of each type (Enumerations are accessed as Int64 there, FMI 3.0 2.2.7.2).
FMI3_TYPE_NAMES = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Enumeration"}
ACCESS = {("independent", "continuous"): "INDEPENDENT", ("input", "continuous"): "INPUT",
          ("input", "discrete"): "INPUT", ("parameter", "tunable"): "TUNABLE", ("parameter", "fixed"): "FIXED",
          ("output", "discrete"): "OUTPUT", ("local", "discrete"): "LOCAL"}


@dataclass(frozen=True)
class EnumItem:
    name: str
    value: int
    description: str


@dataclass(frozen=True)
class EnumType:
    """An Enumeration type (FMI 2.0 <SimpleType>, FMI 3.0 <EnumerationType>)."""

    name: str
    description: str
    items: tuple[EnumItem, ...]

    def allowed(self) -> str:
        return ", ".join(f"{i.value} = {i.name}" for i in self.items)


@dataclass(frozen=True)
class Variable:
    """One variable of the FMU.

    Attributes:
        name: its structured name (FMI 2.0 `q[3]`, FMI 3.0 `q`).
        vr: value reference (its position in the layout).
        type: "Real", "Integer" or "Enumeration" (FMI 3.0: Float64, Int32, Enumeration).
        causality, variability: FMI attributes.
        description: what it is, distinct from every other variable's.
        target: the wrapper's field behind it (FMU_F_<target> in firmware_sim/fmu/pcvcc_fmu.h).
        offset: its first entry in that field.
        count: its entries (more than one only for an FMI 3.0 array).
        unit: its unit ("" for none).
        start: its start values (count of them), or empty when it has none.
        min, max: bounds of an Integer, an Enumeration or a parameter (None for none).
        declared_type: the Enumeration type's name.
    """

    name: str
    vr: int
    type: str
    causality: str
    variability: str
    description: str
    target: str
    offset: int
    count: int = 1
    unit: str = ""
    start: tuple[float | int, ...] = ()
    min: int | float | None = None
    max: int | float | None = None
    declared_type: str = ""

    @property
    def access(self) -> str:
        """How the wrapper lets it be read and set (FMU_A_<access>)."""
        return ACCESS[(self.causality, self.variability)]


def model_identifier(resolved: Resolved) -> str:
    """The FMU's modelIdentifier (also the binary's name): "pcvcc_<model>"."""
    return f"pcvcc_{resolved.model.name}"


def task_start(resolved: Resolved) -> int:
    """The start value of the parameter `task`: 0 (inputs), or the 1-based task export_fmu was given
    (Resolved.config.fmu_task_start: for an engine that cannot set an FMI 2.0 Enumeration
    (libcosim), the FMU then runs that task's path from its defaults)."""
    return resolved.config.fmu_task_start or 0


def with_task_start(resolved: Resolved, task: str) -> Resolved:
    """`resolved` with `task` (a name) as the start value of the parameter task (GUID and XML follow).

    Raises:
        ConfigError: no task of that name.
    """
    import dataclasses

    names = [t.name for t in resolved.tasks]
    if task not in names:
        raise ConfigError(f"unknown task {task!r}", value=task, allowed=names)
    return dataclasses.replace(resolved, config=dataclasses.replace(resolved.config,
                                                                    fmu_task_start=1 + names.index(task)))


def default_task(resolved: Resolved) -> tuple[int, Task]:
    """The 1-based index and entry of the task whose start pose, parameters and duration are the
    FMU's defaults: ok-straight when the config has it, else the first task."""
    return resolved.default_task(DEFAULT_TASK)


def check_fmi(fmi: int) -> None:
    """Raises ConfigError for an FMI version not offered."""
    if fmi not in FMI_VERSIONS:
        raise ConfigError(f"FMI version {fmi!r} is not offered", value=fmi, allowed=FMI_VERSIONS)


# --------------------------------------------------------------------------------------------
# What each entry of the vectors is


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


def _port_size(resolved: Resolved, role: str, kind: str, port: str) -> int:
    return resolved.roles[role].port_size(kind, port)


def fault_text(resolved: Resolved) -> str:
    """The fault bits in words, which stop the robot and which latch."""
    faults = resolved.faults
    by_bit = faults.by_bit()
    named = ", ".join(f"{bit} {faults.words[name]}" for name, bit in by_bit)
    stopping = ", ".join(str(bit) for _, bit in by_bit if bit & faults.stopping)
    latched = " and ".join(str(bit) for _, bit in by_bit if bit & faults.latched)
    return (f"{named}; the robot is stopped (omega = 0) while any of {stopping} is set, and {latched} latch "
            f"(it stays stopped)")


# --------------------------------------------------------------------------------------------
# Types


def fmu_types(resolved: Resolved) -> list[EnumType]:
    """The Enumeration types of the parameters task, solver, on_fault and output_hold."""
    tasks = resolved.tasks
    task_items = [EnumItem("inputs", 0, "the desired path from the r_p and dr_p inputs")]
    task_items += [EnumItem(t.name, i + 1, f"the generated path of task {t.name} ({t.description}) "
                                                f"from t = 0; r_p and dr_p are unused")
                   for i, t in enumerate(tasks)]
    return [
        EnumType("Task", "where the desired path comes from", tuple(task_items)),
        EnumType("Solver", "which controller step runs", (
            EnumItem("auto", 0, "the task's step (tracking when task = inputs)"),
            EnumItem("tracking", 1, "tracking, the DNN of Eq. 27"),
            EnumItem("adjust", 2, "state adjustment, Eq. 37 (no path)"))),
        EnumType("OnFault", "what the FMU does when a stopping fault stops the robot", (
            EnumItem("continue", 0, "the run goes on with omega = 0 while the fault lasts, as the firmware does; "
                                    "doStep returns a warning at the sample instant a stop begins"),
            EnumItem("end", 1, "the FMU ends the run at that sample instant: FMI 2.0 fmi2Discard with "
                               "fmi2Terminated true and fmi2LastSuccessfulTime the instant; FMI 3.0 "
                               "terminateSimulation"))),
        EnumType("OutputHold", "how long the master holds each output (its zero-order hold)", (
            EnumItem("instant", 0, "until the next sample instant: the controller steps at every instant t = k h "
                                   "inside each doStep, a sampled controller at its own rate (for a loop that "
                                   "holds, the master's step is then at most h)"),
            EnumItem("step", 1, "for the whole communication step: one controller step per doStep, at its first "
                                "instant, its command designed for the step's whole number of periods (each "
                                "doStep then spans a whole number of periods from an instant, else it is an "
                                "error)"),
            EnumItem("point", 2, "until the next doStep, a master loop at about h that jitters: one controller step "
                                 "per doStep, at its communication point t_c, its command designed for one period; "
                                 "the controller predicts over the time since the previous doStep"))),
    ]


def _enum(resolved: Resolved, name: str) -> EnumType:
    return next(t for t in fmu_types(resolved) if t.name == name)


# --------------------------------------------------------------------------------------------
# Variables


class _Builder:
    """Appends variables with consecutive value references; a vector becomes scalars (FMI 2.0)
    or one array (FMI 3.0)."""

    def __init__(self, fmi: int):
        self.fmi = fmi
        self.out: list[Variable] = []

    def scalar(self, **kw: Any) -> None:
        self.out.append(Variable(vr=len(self.out), **kw))

    def vector(self, name: str, target: str, offset: int, *, units: list[str], entry_texts: list[str],
               whole: str, starts: list | None = None, entry_names: list[str] | None = None, **kw: Any) -> None:
        """A vector of len(units) entries: per entry `entry_texts[i]` (FMI 2.0's descriptions),
        `whole` the array's description (FMI 3.0), units per entry (an array has one, or none
        when they differ)."""
        n = len(units)
        if self.fmi == 2:
            names = entry_names or [f"{name}[{i + 1}]" for i in range(n)]
            for i in range(n):
                self.scalar(name=names[i], target=target, offset=offset + i, unit=units[i],
                            description=entry_texts[i], start=(starts[i],) if starts is not None else (), **kw)
        else:
            unit = units[0] if len(set(units)) == 1 else ""
            self.scalar(name=name, target=target, offset=offset, count=n, unit=unit, description=whole,
                        start=tuple(starts) if starts is not None else (), **kw)


def fmu_variables(resolved: Resolved, fmi: int = 2) -> list[Variable]:
    """The FMU's variables of the resolved model for FMI version `fmi`, in modelDescription order.

    Raises:
        ConfigError: an FMI version not offered, a parameter with a unit the XML cannot declare,
            or step ports of other sizes than the layout assumes.
    """
    check_fmi(fmi)
    _check_ports(resolved)
    _, task = default_task(resolved)
    b = _Builder(fmi)
    if fmi == 3:
        b.scalar(name="time", type="Real", causality="independent", variability="continuous", unit="s",
                 target="TIME", offset=0,
                 description="the FMU's time (the independent variable); the controller steps at t = k h")
    _inputs(b, resolved.model.m, task)
    _parameters(b, resolved, task)
    _enumerations(b, resolved)
    _outputs(b, resolved)
    _check_unique(b.out)
    return b.out


def _check_ports(resolved: Resolved) -> None:
    """The step's ports must have the sizes the layout assumes, and the parameters fill p."""
    model = resolved.model
    for port, size in (("q", model.nq), ("r_p", 6), ("dr_p", 6), ("p", model.np), ("s", 6)):
        if _port_size(resolved, "step", "inputs", port) != size:
            raise ConfigError(f"the step's input {port!r} has {_port_size(resolved, 'step', 'inputs', port)} "
                              f"entries, the FMU layout {size}", value=port)
    if sum(f.size for f in resolved.parameters) != model.np:
        raise ConfigError(f"the parameter layout does not fill p ({model.np} entries)", value=model.np)


def _inputs(b: _Builder, m: int, task: Task) -> None:
    """The inputs: the measured q and its age, the desired path and the sequence counter."""
    q_entries = _q_entries(m)
    b.vector("q", "Q", 0, type="Real", causality="input", variability="continuous",
             units=[u for _, u, _ in q_entries],
             entry_texts=[f"measured configuration: {name}, {text}" for name, _, text in q_entries],
             whole=(f"measured configuration q = (x_sp, y_sp [m], mu [rad], phi_l, phi_r [rad], left arm joints "
                    f"1..{m}, right arm joints 1..{m} [rad]); the entries differ in unit, so the array declares none"),
             starts=list(task.q0))
    b.scalar(name="age", type="Real", causality="input", variability="continuous", unit="", target="AGE", offset=0,
             start=(-1.0,),
             description=("the measurement's age when the master sets it, in periods: the controller predicts q over it "
                          "(a varying delay is compensated exactly); -1 (the start) means unknown: the configured "
                          "delay ctl_delay"))
    points = _point_entries()
    b.vector("r_p", "R_P", 0, type="Real", causality="input", variability="continuous", units=["m"] * 6,
             entry_texts=[f"desired point, {p} (task = inputs; unused for a built-in path)" for p in points],
             whole="desired points of both hands, left x, y, z then right x, y, z (task = inputs; unused for a "
                   "built-in path); the start values hold the hands where q's start values put them",
             starts=list(task.r0))
    b.vector("dr_p", "DR_P", 0, type="Real", causality="input", variability="continuous", units=["m/s"] * 6,
             entry_texts=[f"desired point's rate, {p} (task = inputs; unused for a built-in path)" for p in points],
             whole="rates of the desired points, left x, y, z then right x, y, z (task = inputs; unused for a "
                   "built-in path)",
             starts=[0.0] * 6)
    b.vector("ddr_p", "DDR_P", 0, type="Real", causality="input", variability="continuous", units=["m/s2"] * 6,
             entry_texts=[f"desired point's second derivative, {p} (task = inputs; 0: the controller aims at the "
                          f"first-order extrapolation over the period)" for p in points],
             whole="second derivatives of the desired points, left x, y, z then right x, y, z (task = inputs; 0: the "
                   "controller aims at the first-order extrapolation over the period)",
             starts=[0.0] * 6)
    b.scalar(name="seq", type="Integer", causality="input", variability="discrete", target="SEQ", offset=0,
             start=(0,),
             description=("measurement sequence counter, optional. Left alone, every sample instant takes q as a "
                          "fresh measurement and no stale-sensor check runs. Its first change from its value when "
                          "initialization ended arms the check for the rest of the run: from then on q is fresh only "
                          "at a sample instant where seq differs from the previous instant's, a held q is predicted "
                          "over its age, and one not fresh for stale_periods periods stops the robot (fault 4, "
                          "stale sensor). Count measurements from 1 and it is armed from the first"))


def allowed_words(f: Parameter) -> str:
    """A parameter's range as the FMU's texts say it: "0 or more", "any value", "0 or less", "(0, 1]".

    The check's outer bound BIG (pcvcc.controller.params) keeps every product of the step finite;
    it is no limit of the robot's, so the texts leave it out (the C strings keep f.range)."""
    if f.min > -BIG and f.max < BIG:
        return f.range
    if f.min <= -BIG and f.max >= BIG:
        return "any value"
    if f.min <= -BIG:
        return f"less than {f.max:g}" if f.open_max else f"{f.max:g} or less"
    return f"more than {f.min:g}" if f.open_min else f"{f.min:g} or more"


def _parameters(b: _Builder, resolved: Resolved, task: Task) -> None:
    """The entries of p, each field a tunable parameter (a count an Integer), the task's starts."""
    params = scalar_names((f.name, f.size) for f in resolved.parameters)
    p0 = task.params["pcvcc"]
    for f in resolved.parameters:
        if f.unit and f.unit not in SI_UNITS:   # "": entries of mixed units (m and rad), none declared
            raise ConfigError(f"parameter {f.name} has unit {f.unit!r}, which the FMU does not define",
                              value=f.unit, allowed=sorted(SI_UNITS))
        names = params[f.offset:f.offset + f.size]
        if f.count is not None:   # a whole number of periods: an Integer (p carries it as a double)
            b.scalar(name=f.name, type="Integer", causality="parameter", variability="tunable", target="P",
                     offset=f.offset, description=f"{f.description} (a whole number of periods"
                                                 f"{', ' + allowed_words(f) if f.range else ''})",
                     start=(int(p0[f.offset]),), min=f.count.min, max=f.count.max)
            continue
        entries = f.entries
        allowed = f"; allowed {allowed_words(f)}, checked when set" if f.range else ""
        whole = (f"{f.description}{allowed}" if f.size == 1
                 else f"{f.description} ({f.size} entries: {entries[0]}, ..., {entries[-1]}){allowed}")
        b.vector(f.name, "P", f.offset, type="Real", causality="parameter", variability="tunable",
                 units=[f.unit] * f.size, entry_names=names,
                 entry_texts=[whole if f.size == 1 else f"{f.description}: {e}{allowed}" for e in entries],
                 whole=whole, starts=list(p0[f.offset:f.offset + f.size]), min=f.min, max=f.max)


def _enumerations(b: _Builder, resolved: Resolved) -> None:
    """The fixed parameters task, solver, on_fault and output_hold (Enumerations, fmu_types)."""
    for key, var, text in (("Task", "task", "desired path: inputs (the default) takes r_p and dr_p from the inputs; "
                                            "a task's name runs that task's generated path from t = 0, and r_p and "
                                            "dr_p are then unused"),
                           ("Solver", "solver", "controller step: auto (the default) is the task's, tracking for "
                                                "task = inputs"),
                           ("OnFault", "on_fault", "when a stopping fault stops the robot: continue (the default) "
                                                   "goes on with omega = 0 while it lasts, end ends the run at that "
                                                   "sample instant"),
                           ("OutputHold", "output_hold", "how long the master holds each output: instant (the "
                                                         "default) steps the controller at every sample instant; "
                                                         "step designs one command per doStep for its whole "
                                                         "length; point steps once per doStep at its "
                                                         "communication point")):
        items = _enum(resolved, key).items
        if var == "task" and task_start(resolved):
            text += f"; this FMU starts with task = {items[task_start(resolved)].name} (exported for it)"
        b.scalar(name=var, type="Enumeration", causality="parameter", variability="fixed", target=var.upper(),
                 offset=0, declared_type=key, description=text, start=(task_start(resolved) if var == "task" else 0,),
                 min=items[0].value, max=items[-1].value)


def _outputs(b: _Builder, resolved: Resolved) -> None:
    """The outputs omega, track_err, fault and active, and the local solver state s."""
    m, n = resolved.model.m, resolved.model.n_omega
    b.vector("omega", "OMEGA", 0, type="Real", causality="output", variability="discrete", units=["rad/s"] * n,
             entry_texts=[f"commanded velocity, {e}: the last sample instant's, held until the next"
                          for e in _omega_entries(m)],
             whole=f"commanded velocities, left wheel, right wheel, left arm joints 1..{m}, right arm joints "
                   f"1..{m}: the last sample instant's, held until the next")
    b.scalar(name="track_err", type="Real", causality="output", variability="discrete", unit="m", target="TRACK_ERR",
             offset=0, description="tracking error |r_p - r| of the last sample instant (the step's own kinematics)")
    b.scalar(name="fault", type="Integer", causality="output", variability="discrete", target="FAULT", offset=0,
             description=f"fault bits of the last sample instant, 0 when healthy: {fault_text(resolved)}")
    b.vector("active", "ACTIVE", 0, type="Integer", causality="output", variability="discrete", units=[""] * n,
             entry_texts=[f"+1 / -1 where omega[{i + 1}] sits on its upper / lower bound, 0 inside"
                          for i in range(n)],
             whole="+1 / -1 where an entry of omega sits on its upper / lower bound, 0 inside", min=-1, max=1)
    b.vector("s", "S", 0, type="Real", causality="local", variability="discrete", units=["m/s"] * 6,
             entry_texts=[f"solver state s the next controller step starts from, entry {i + 1}" for i in range(6)],
             whole="solver state s (Eq. 26) the next controller step starts from")


def _check_unique(variables: list[Variable]) -> None:
    for what in ("name", "description"):
        values = [getattr(v, what) for v in variables]
        dup = sorted({x for x in values if values.count(x) > 1})
        if dup:
            raise ConfigError(f"FMU variable {what}s are not unique: {'; '.join(dup)}", value=dup)


def outputs(variables: list[Variable]) -> list[Variable]:
    return [v for v in variables if v.causality == "output"]


def fmu_guid(resolved: Resolved, fmi: int = 2) -> str:
    """The FMU's GUID (FMI 3.0: instantiation token): an RFC 4122 name-based UUID (version 5) of a
    digest of the resolved model (its JSON data) and the variable layout, so the same inputs give
    the same GUID."""
    data = dict(layout_version=LAYOUT_VERSION, fmi=fmi, resolved=resolved.to_dict(),
                variables=[asdict(v) for v in fmu_variables(resolved, fmi)])
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    return "{" + str(uuid.uuid5(_NAMESPACE, digest)) + "}"


# The namespace of pcvcc's FMU GUIDs: a fixed UUID (itself version 5, of pcvcc's name in the URL space).
_NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "pcvcc:fmu")
