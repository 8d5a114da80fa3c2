"""The CasADi Functions that become C: what is generated for one config, named and checked.

Every Function is grouped by its *role* (the controller step, the plant step, the measurement,
the desired path). Functions of one role share one interface (input and output names and sizes),
so that the hand-written harness can call any of them through one set of indices; the generated
header exports those indices and sizes, read here from the Functions themselves.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.codegen import fold
from pcvcc.codegen.path_lookup import has_lookup
from pcvcc.config.schema import SOLVERS, Config
from pcvcc.controller import param_check
from pcvcc.controller.robot_entries import FixedEntries, fixed_check_function, fixed_entries
from pcvcc.controller.step import config_step
from pcvcc.errors import ConfigError
from pcvcc.tasks.log import log_function
from pcvcc.tasks.paths import path_function
from pcvcc.tasks.robots import initial_configuration, robot_for
from pcvcc.tasks.world import sense_function, servo_function

# The C file each role is emitted into (<name>_<file>.c/.h). The controller (the steps, their
# stages and the checks of what is set or restored) is what a firmware links; the plant (servos),
# the sensor, the measurement, the log row and the paths are the simulated world around it.
ROLE_FILES = {"step": "controller", "check_params": "controller", "check_memory": "controller", "plant": "plant",
              "sense": "plant",
              "measure": "plant", "log": "plant", "path": "paths"}
FIRMWARE_ROLES = tuple(k for k, f in ROLE_FILES.items() if f == "controller")
_TASK_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")


@dataclass(frozen=True)
class Port:
    """One input or output of a role: its name, index and length."""

    name: str
    index: int
    size: int


@dataclass(frozen=True)
class Role:
    """Functions sharing one interface.

    Attributes:
        key: the role's name in C macros ("step" -> PCVCC_<NAME>_STEP_IN_Q).
        functions: label -> Function, in the order they are emitted (labels: the solver for
            "step", the task name for "path", the role's key otherwise).
        inputs: the shared inputs.
        outputs: the shared outputs.
    """

    key: str
    functions: dict[str, ca.Function]
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]


def c_identifier(task_name: str) -> str:
    """The C identifier fragment of a task name ("ok-straight" -> "ok_straight")."""
    return task_name.replace("-", "_")


def measure_function(config: Config, name: str) -> ca.Function:
    """The measurement from the symbolic model: q -> (r[6], s_l[3]) [m]."""
    model = robot_for(config)
    q = ca.SX.sym("q", model.nq)
    return ca.Function(name, [q], [model.r(q), model.s_l(q)], ["q"], ["r", "s_l"])


def renamed(f: ca.Function, name: str) -> ca.Function:
    """`f` as an SX Function called `name`, every output dense, common subexpressions merged.

    Dense outputs matter: a structurally zero output (r_p' of a path that stands still) would
    otherwise be left unwritten by the C, and the caller would read whatever was there before.
    An MX Function that looks its segment up in a table (a path of the user's own,
    pcvcc.tasks.paths.table_row) stays MX: SX has no table lookup.
    """
    if has_lookup(f):
        ins = f.mx_in()
        outs = f.call(ins, True, False)   # inlined: the lookup and the call, not a call of f
    else:
        f = f if f.is_a("SXFunction") else f.expand()
        ins = f.sx_in()
        outs = f.call(ins)
    outs = [ca.densify(o) for o in outs]
    # cse merges nodes that compute the same operation on the same operands (the kinematics
    # builds sin and cos of a joint more than once): the same values, fewer instructions
    return ca.Function(name, ins, outs, f.name_in(), f.name_out(), {"cse": True})


def _ports(f: ca.Function, kind: str) -> tuple[Port, ...]:
    names = f.name_in() if kind == "in" else f.name_out()
    out = []
    for i, port in enumerate(names):
        sp = f.sparsity_in(i) if kind == "in" else f.sparsity_out(i)
        if sp.size2() != 1 or not sp.is_dense():
            raise ConfigError(f"{f.name()}: {kind}put {port!r} is {sp.size1()}x{sp.size2()} "
                              f"({sp.nnz()} nonzeros); generated interfaces take dense column vectors",
                              value=port)
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", port):
            raise ConfigError(f"{f.name()}: {kind}put name {port!r} is not a C identifier", value=port)
        out.append(Port(port, i, sp.size1()))
    return tuple(out)


def make_role(key: str, functions: dict[str, ca.Function]) -> Role:
    """Group `functions` under `key`, checking that they share one interface."""
    first = next(iter(functions.values()))
    inputs, outputs = _ports(first, "in"), _ports(first, "out")
    for f in functions.values():
        if (_ports(f, "in"), _ports(f, "out")) != (inputs, outputs):
            raise ConfigError(f"role {key!r}: {f.name()} has interface {f} but {first.name()} has {first}; "
                              "functions of one role must share their inputs and outputs", value=f.name())
    return Role(key=key, functions=functions, inputs=inputs, outputs=outputs)


def task_identifiers(config: Config) -> dict[str, str]:
    """Task name -> its C identifier fragment; names that cannot be told apart in C are refused."""
    idents: dict[str, str] = {}
    for task in config.tasks:
        if not _TASK_NAME.fullmatch(task):
            raise ConfigError(f"task name {task!r} cannot name C symbols: use letters, digits, '_' and '-'",
                              value=task)
        ident = c_identifier(task)
        clash = [t for t, i in idents.items() if i == ident]
        if clash:
            raise ConfigError(f"tasks {clash[0]!r} and {task!r} both become C identifier {ident!r}", value=task)
        idents[task] = ident
    return idents


def model_roles(config: Config) -> dict[str, Role]:
    """Every Function generated for `config`, at its period, by role.

    Returns:
        {"step": tracking and adjust steps, "check": the checks of the parameters and of a
        restored memory, "plant": the servos and platform over one period, "sense": a reading of
        q, "measure": r and s_l of q, "log": a log row, "path": one r_p(t), r_p'(t), r_p''(t) per
        task},
        every Function named "<config.name>_<role>...".
    """
    name = config.name
    model = robot_for(config)
    steps = {solver: config_step(config, model, solver, f"{name}_step_{solver}") for solver in SOLVERS}
    checks = param_check.check_functions(config, name)
    paths = {}
    for task, ident in task_identifiers(config).items():
        spec = config.tasks[task]
        r0 = np.asarray(model.r(initial_configuration(config, spec.initial))).ravel()
        # named before renaming: a path of the user's own calls its `<name>_segment` Function
        fname = f"{name}_path_{ident}"
        paths[task] = renamed(path_function(spec.path, spec.duration, r0, name=fname), fname)
    return {
        "step": make_role("step", steps),
        "check_params": make_role("check_params", {"check_params": checks["params"]}),
        "check_memory": make_role("check_memory", {"check_memory": checks["memory"]}),
        "plant": make_role("plant", {"plant": servo_function(config, f"{name}_plant_step")}),
        "sense": make_role("sense", {"sense": sense_function(config, f"{name}_sense")}),
        "measure": make_role("measure", {"measure": measure_function(config, f"{name}_measure")}),
        "log": make_role("log", {"log": renamed(log_function(config.m), f"{name}_log_row")}),
        "path": make_role("path", paths),
    }


def fixed_geometry_roles(config: Config, roles: dict[str, Role]) -> tuple[dict[str, Role], FixedEntries]:
    """`roles` of a fixed-geometry build: each step with the robot's entries of p folded into
    constants at the config's precision (codegen/fold.py; which entries:
    pcvcc.controller.robot_entries), and the parameter check that refuses any other value for
    them. The steps keep their ports (p included), so every caller calls them unchanged."""
    fixed = fixed_entries(config)
    steps = {label: fold.fold(f, "p", fixed.by_index, config.precision, f.name())
             for label, f in roles["step"].functions.items()}
    check = fixed_check_function(config, roles["check_params"].functions["check_params"].name(), fixed)
    return dict(roles, step=make_role("step", steps),
                check_params=make_role("check_params", {"check_params": check})), fixed


def called_functions(f: ca.Function) -> list[ca.Function]:
    """The SX Functions an MX Function calls (a staged step's stages), in call order; [f] for an
    SX Function."""
    if f.is_a("SXFunction"):
        return [f]
    out = []
    for k in range(f.n_instructions()):
        if f.instruction_id(k) == ca.OP_CALL:
            g = f.instruction_MX(k).which_function()
            if g.name() not in [h.name() for h in out]:
                out.append(g)
    return out


def operation_count(f: ca.Function) -> int:
    """Arithmetic operations of an SX Function: its instructions less input reads, output
    writes and constant loads; of an MX Function (a staged step, a path with a table lookup),
    those of every SX Function it calls, once per call, and one for each table lookup (a binary
    search: about log2 of its knots comparisons)."""
    if not f.is_a("SXFunction"):
        calls = [f.instruction_MX(k).which_function() for k in range(f.n_instructions())
                 if f.instruction_id(k) == ca.OP_CALL]
        lookups = sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) == ca.OP_LOW)
        return sum(operation_count(g) for g in calls) + lookups
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in skip)
