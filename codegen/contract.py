"""The generated contract: what generation resolves and every renderer and reader takes, typed.

`generate.resolve` builds one `Resolved` of frozen records (the model, its ports, parameters,
tasks, plants, log ...). The headers, the FMU's files and the C backend read its attributes,
never string keys, and `<name>_resolved.json` is `Resolved.to_json()`; `Resolved.load` reads it
back through the same types. Each record checks its fields when it is made, so a field that is
missing, renamed or of the wrong type fails where it is produced (generation, or reading the
JSON), with a message naming the record and the field, instead of a KeyError in a renderer.

The JSON keys are the field names (`Resolved.generated` is written as "_generated", so that the
banner sorts first); an optional field that is None is left out (a staged step's `stages`).
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pcvcc.errors import PcvccError


class ContractError(PcvccError):
    """A record of the generated contract is missing a field, has one it does not declare, or
    holds a value of another type."""


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _check(value: Any, tp: Any, where: str) -> None:
    """Raise ContractError unless `value` is of the annotated type `tp` (the subset the contract
    uses: str, int, float (an int is one too), bool, None, Any, tuple[X, ...], dict[str, X],
    unions and records)."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return
    if origin in (typing.Union, types.UnionType):
        errors = []
        for option in typing.get_args(tp):
            try:
                _check(value, option, where)
                return
            except ContractError as e:
                errors.append(e)
        raise ContractError(f"{where} is {value!r}, not {_type_name(tp)}", value=value)
    if tp is type(None):
        ok = value is None
    elif tp is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif tp is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif tp in (str, bool):
        ok = isinstance(value, tp)
    elif origin is tuple:
        if not isinstance(value, tuple):
            raise ContractError(f"{where} is a {type(value).__name__}, not a tuple", value=value)
        (item, _) = typing.get_args(tp)
        for i, v in enumerate(value):
            _check(v, item, f"{where}[{i}]")
        return
    elif origin is dict:
        if not isinstance(value, dict):
            raise ContractError(f"{where} is a {type(value).__name__}, not a dict", value=value)
        _, item = typing.get_args(tp)
        for k, v in value.items():
            if not isinstance(k, str):
                raise ContractError(f"{where} has the key {k!r}, not a string", value=k)
            _check(v, item, f"{where}[{k!r}]")
        return
    elif isinstance(tp, type) and issubclass(tp, Record):
        ok = isinstance(value, tp)
    else:
        raise ContractError(f"{where}: the contract cannot check the type {_type_name(tp)}")
    if not ok:
        raise ContractError(f"{where} is {value!r} ({type(value).__name__}), not {_type_name(tp)}", value=value)


def _from_json(value: Any, tp: Any, where: str) -> Any:
    """`value` as read from JSON turned into the annotated type: lists into tuples, objects into
    records; scalars as they are (checked when the record is made)."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = [o for o in typing.get_args(tp) if o is not type(None)]
        if value is None or len(options) != 1:
            return value
        return _from_json(value, options[0], where)
    if origin is tuple and isinstance(value, list):
        (item, _) = typing.get_args(tp)
        return tuple(_from_json(v, item, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is dict and isinstance(value, dict):
        _, item = typing.get_args(tp)
        return {k: _from_json(v, item, f"{where}[{k!r}]") for k, v in value.items()}
    if isinstance(tp, type) and issubclass(tp, Record) and isinstance(value, dict):
        return tp.from_dict(value, where)
    return value


def _to_json(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, (tuple, list)):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _to_json(v) for k, v in value.items()}
    return value


def key_of(f: dataclasses.Field) -> str:
    """A field's JSON key: its name, or its metadata's `key`."""
    return f.metadata.get("key", f.name)


class _Fields(type):
    """Records are made by keyword: one that is not a field, or a field left out, is a
    ContractError naming the record and the field (not a TypeError from deep in dataclasses)."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        fields = dataclasses.fields(cls)
        given = {f.name for f in fields[:len(args)]} | set(kwargs)
        unknown = sorted(set(kwargs) - {f.name for f in fields})
        missing = [f.name for f in fields if f.name not in given and f.default is dataclasses.MISSING
                   and f.default_factory is dataclasses.MISSING]
        if unknown or missing:
            parts = ([f"unknown field {', '.join(map(repr, unknown))}"] if unknown else []) + \
                    ([f"no field {', '.join(map(repr, missing))}"] if missing else [])
            raise ContractError(f"{cls.__name__}: {'; '.join(parts)}", value=unknown or missing,
                                allowed=[f.name for f in fields])
        return super().__call__(*args, **kwargs)


@dataclass(frozen=True)
class Record(metaclass=_Fields):
    """A frozen record of the contract: made by keyword, its fields checked against their
    annotations when made."""

    @classmethod
    def hints(cls) -> dict[str, Any]:
        if "_own_hints" not in cls.__dict__:
            cls._own_hints = typing.get_type_hints(cls)
        return cls._own_hints

    def __post_init__(self) -> None:
        hints = self.hints()
        for f in dataclasses.fields(self):
            _check(getattr(self, f.name), hints[f.name], f"{type(self).__name__}.{f.name}")

    def to_dict(self) -> dict[str, Any]:
        """The record as JSON data (an optional field that is None left out)."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is None and f.metadata.get("omit_none"):
                continue
            out[key_of(f)] = _to_json(value)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "") -> Record:
        """The record of JSON data; every field it declares must be there (but an optional one)
        and no other."""
        where = where or cls.__name__
        if not isinstance(data, dict):
            raise ContractError(f"{where} is not an object", value=data)
        hints = cls.hints()
        fields = dataclasses.fields(cls)
        keys = {key_of(f) for f in fields}
        unknown = sorted(set(data) - keys)
        missing = sorted(key_of(f) for f in fields if key_of(f) not in data and not f.metadata.get("omit_none"))
        if unknown or missing:
            parts = ([f"no field {', '.join(map(repr, missing))}"] if missing else []) + \
                    ([f"unknown field {', '.join(map(repr, unknown))}"] if unknown else [])
            raise ContractError(f"{where} ({cls.__name__}): {'; '.join(parts)}",
                                value=unknown or missing, allowed=sorted(keys))
        kw = {f.name: _from_json(data.get(key_of(f)), hints[f.name], f"{where}.{key_of(f)}") for f in fields}
        return cls(**kw)


def _omit_none() -> Any:
    return field(default=None, metadata={"omit_none": True})


# --------------------------------------------------------------------------------------------
# The records


@dataclass(frozen=True)
class Generator(Record):
    """What generated the files: versions, the FK route and CasADi's code-generation options."""

    pcvcc: str
    casadi: str
    pinocchio: str
    fk_route: str
    casadi_options: dict[str, Any]

    @property
    def single(self) -> bool:
        """casadi_real is float."""
        return self.casadi_options["casadi_real"] == "float"


@dataclass(frozen=True)
class Model(Record):
    """The model's dimensions and timing."""

    name: str
    m: int
    nq: int
    n_omega: int
    np: int
    rate_hz: float
    period_s: float
    plant_substeps: int


@dataclass(frozen=True)
class Count(Record):
    """A whole-number parameter's smallest and largest value."""

    min: int
    max: int


@dataclass(frozen=True)
class Parameter(Record):
    """One field of the parameter vector p: where it is, what its entries are and what it allows."""

    name: str
    offset: int
    size: int
    unit: str
    description: str
    entries: tuple[str, ...]
    count: Count | None
    range: str
    min: float
    max: float
    open_min: bool
    open_max: bool


@dataclass(frozen=True)
class VectorField(Record):
    """One field of a named vector (the memory, a plant's data w)."""

    name: str
    offset: int
    size: int
    unit: str
    description: str


@dataclass(frozen=True)
class StepPort(Record):
    """One port of the controller step, as its structs hold it."""

    name: str
    size: int
    unit: str
    description: str
    memory: bool
    default: float | None


@dataclass(frozen=True)
class StepPorts(Record):
    inputs: tuple[StepPort, ...]
    outputs: tuple[StepPort, ...]


@dataclass(frozen=True)
class Platform(Record):
    r_w: float
    a: float


@dataclass(frozen=True)
class Block(Record):
    """A block of p: its offset and size."""

    offset: int
    size: int


@dataclass(frozen=True)
class FixedEntry(Record):
    """One entry of p a fixed-geometry build folded into its step: where, what, and its value."""

    index: int
    label: str
    value: float
    words: str


@dataclass(frozen=True)
class FixedGeometry(Record):
    """What a fixed-geometry build (pcvcc/controller/robot_entries.py) fixed: each folded field
    with why it describes the robot, and every folded entry with the build's value."""

    fields: dict[str, str]
    entries: tuple[FixedEntry, ...]


@dataclass(frozen=True)
class Plant(Record):
    """One kinematic plant of the config's table, as the C world runs it."""

    name: str
    description: str
    age_min: int
    age_max: int
    age_known: int
    dropout_every: int
    dropout_min: int
    dropout_max: int
    jitter: float
    seed: int
    world: tuple[float, ...]
    controller: tuple[float, ...]


@dataclass(frozen=True)
class Port(Record):
    name: str
    size: int


@dataclass(frozen=True)
class Role(Record):
    """One role of the generated functions (step, plant, log ...): its functions by label, and
    their ports."""

    functions: dict[str, str]
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]

    def port_size(self, kind: str, name: str) -> int:
        """The size of input (`kind` "inputs") or output `name`."""
        return next(p.size for p in getattr(self, kind) if p.name == name)


@dataclass(frozen=True)
class Function(Record):
    """A generated function: its role, file, size and work (from its C, LP64 bytes)."""

    role: str
    file: str
    n_instructions: int
    n_nodes: int
    n_operations: int
    n_input_reads: int
    n_output_writes: int
    n_constants: int
    sz_arg: int
    sz_res: int
    sz_iw: int
    sz_w: int
    work_bytes: int
    stages: dict[str, int] | None = _omit_none()


@dataclass(frozen=True)
class Log(Record):
    columns: tuple[str, ...]


@dataclass(frozen=True)
class Faults(Record):
    """The fault bits, which stop the robot and which latch, and each in words."""

    bits: dict[str, int]
    stopping: int
    latched: int
    words: dict[str, str]

    def by_bit(self) -> list[tuple[str, int]]:
        return sorted(self.bits.items(), key=lambda kv: kv[1])


@dataclass(frozen=True)
class Task(Record):
    """One task of the config: its start, length, parameters per scheme and path function."""

    name: str
    description: str
    solver: str
    duration: float
    steps: int
    q0: tuple[float, ...]
    r0: tuple[float, ...]
    params: dict[str, tuple[float, ...]]
    path_function: str
    ident: str


# A joint's limit: a number, or "inf" / "-inf" for a continuous joint (JSON has no number for them)
Limit = float | str


@dataclass(frozen=True)
class ConfigArm(Record):
    """One arm of the config, as generation resolved it: the URDF portable ("pcvcc:NAME" for a
    shipped one) with the SHA-256 of its content, which is what the model is built from."""

    urdf: str
    urdf_sha256: str
    frame: str
    frame_type: str
    base: str
    lock: tuple[Any, ...]
    mount_rpy: tuple[float, ...]


@dataclass(frozen=True)
class ResolvedConfig(Record):
    """The config the files were generated from (`generate.portable_config`): its keys as the
    JSON has them. The tables the config's own schema checks (pcvcc/config/schema.py) and the
    generated files read through the other records (Plant, Task) stay plain data here."""

    name: str
    precision: str
    m: int
    rate_hz: float
    kkt_floor: float
    stale_periods: int
    max_delay_periods: int
    omega_min: tuple[Limit, ...]
    omega_max: tuple[Limit, ...]
    theta_min: tuple[Limit, ...]
    theta_max: tuple[Limit, ...]
    left: ConfigArm
    right: ConfigArm
    platform: dict[str, float]
    controller: dict[str, Any]
    monitors: dict[str, float]
    prerun_rate_hz: float
    prerun_max_err: float
    run_max_err: float
    log_full_s: float
    log_rate_hz: float
    plants: dict[str, dict[str, Any]]
    tasks: dict[str, dict[str, Any]]
    # only in an FMU exported for one task (codegen/fmu_layout.py, with_task_start): that task's
    # 1-based index, the start value of the FMU's parameter `task`
    fmu_task_start: int | None = _omit_none()


@dataclass(frozen=True)
class Resolved(Record):
    """The fully resolved model: what <name>_resolved.json holds and every generated file is
    rendered from."""

    generated: str = field(metadata={"key": "_generated"})
    generator: Generator
    config: ResolvedConfig
    model: Model
    parameters: tuple[Parameter, ...]
    step_ports: StepPorts
    platform: Platform
    controller_block: Block
    memory: tuple[VectorField, ...]
    world: tuple[VectorField, ...]
    plants: tuple[Plant, ...]
    roles: dict[str, Role]
    functions: dict[str, Function]
    log: Log
    faults: Faults
    schemes: tuple[str, ...]
    solvers: tuple[str, ...]
    tasks: tuple[Task, ...]
    firmware_roles: tuple[str, ...]
    simulation_roles: tuple[str, ...]
    simulation_headers: tuple[str, ...]
    files: tuple[str, ...]
    # only in a fixed-geometry build's (`pcvcc generate --fixed-geometry`)
    fixed_geometry: FixedGeometry | None = _omit_none()

    def __post_init__(self) -> None:
        """JSON objects come back with their keys sorted: the roles, their functions and the
        function records are put in their one meaningful order here (the roles as firmware_roles
        then simulation_roles list them, a role's functions by task when they are the tasks' (the
        paths), else by solver), so that
        what generation renders from and what a reader reads back are the same."""
        super().__post_init__()
        by_task = {t.name: i for i, t in enumerate(self.tasks)}
        by_solver = {s: i for i, s in enumerate(self.solvers)}
        order = [*self.firmware_roles, *self.simulation_roles]
        order += sorted(k for k in self.roles if k not in order)
        missing = [k for k in order if k not in self.roles]
        if missing:
            raise ContractError(f"Resolved.roles has no role {', '.join(map(repr, missing))}", value=missing)
        roles = {}
        for key in order:
            role = self.roles[key]
            rank = by_task if set(role.functions) <= set(by_task) else by_solver
            labels = sorted(role.functions, key=lambda label: (rank.get(label, len(rank)), label))
            roles[key] = dataclasses.replace(role, functions={label: role.functions[label] for label in labels})
        object.__setattr__(self, "roles", roles)
        names = [f for role in roles.values() for f in role.functions.values()]
        names += sorted(f for f in self.functions if f not in names)
        absent = [f for f in names if f not in self.functions]
        if absent:
            raise ContractError(f"Resolved.functions has no record of {', '.join(absent)}", value=absent)
        object.__setattr__(self, "functions", {f: self.functions[f] for f in names})

    def to_json(self) -> str:
        """The text of <name>_resolved.json: sorted, indented, one newline at the end."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"

    @classmethod
    def from_json(cls, text: str, where: str = "resolved") -> Resolved:
        try:
            data = json.loads(text)
        except ValueError as e:
            raise ContractError(f"{where} is not JSON: {e}") from e
        return cls.from_dict(data, where)

    @classmethod
    def load(cls, path: Path | str) -> Resolved:
        """Read <name>_resolved.json through the contract's types (ContractError naming the
        field that does not fit)."""
        path = Path(path)
        return cls.from_json(path.read_text(), path.name)

    def function_names(self, keys: typing.Iterable[str]) -> list[str]:
        """The functions of the roles `keys`, in their order."""
        return [f for key in keys for f in self.roles[key].functions.values()]

    def largest_work(self, keys: typing.Iterable[str], size: str) -> int:
        """The largest work size `size` ("sz_w", ...) of the roles' functions, at least 1 (so
        that it can size a C array)."""
        return max([1] + [getattr(self.functions[f], size) for f in self.function_names(keys)])

    def default_task(self, preferred: str) -> tuple[int, Task]:
        """The 1-based index and entry of task `preferred`, or of the first task when the config
        has none of that name."""
        for i, task in enumerate(self.tasks):
            if task.name == preferred:
                return i + 1, task
        return 1, self.tasks[0]

    def task(self, name: str) -> Task | None:
        return next((t for t in self.tasks if t.name == name), None)

    def plant(self, name: str) -> Plant | None:
        return next((p for p in self.plants if p.name == name), None)
