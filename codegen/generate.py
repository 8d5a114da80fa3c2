"""Generate the C of one config: the fixed file set in <out>/<name>/, byte-identical on rerun.

Files, all named after the config (here "sim"):

* ``sim_controller.c/.h``: what a firmware links: the controller steps ``sim_step_tracking`` and
  ``sim_step_adjust`` (each calling its stages: estimator, law, finish) and the checks of set
  parameters and restored memory, ``sim_check_params`` and ``sim_check_memory``.
* ``sim_interface.h`` (through ``pcvcc_model.h``): the firmware interface: dimensions, period,
  parameter layout and ranges, the step's ports as structs, fault bits, work sizes.
* ``sim_plant.c/.h``: the simulated world: the plant over one period, ``sim_plant_step``, the
  sensor ``sim_sense``, the measurement ``sim_measure`` (r and s_l of q) and the log row.
* ``sim_paths.c/.h``: each task's desired path, ``sim_path_<task>``.
* ``sim_simulation.h`` (through ``pcvcc_sim.h``): their ports, the task and plant tables, the log
  layout.
* ``sim_resolved.json``: the resolved config and everything the headers are rendered from.

Everything is rendered in memory and checked before the first file is written; a file is
rewritten only when its bytes change, so that an up-to-date tree keeps its timestamps.
"""

from __future__ import annotations

import dataclasses
import filecmp
import hashlib
import json
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from pcvcc import __version__
from pcvcc.codegen import contract, emit, functions
from pcvcc.codegen.header import (MODEL_HEADER, SIM_HEADER, render_entry_header, render_interface_header,
                                  render_simulation_header)
from pcvcc.config import DEFAULT_CONFIG, load_config
from pcvcc.config.schema import KINEMATIC, SOLVERS, Config
from pcvcc.config.starts import runnable_config, solved_tasks
from pcvcc.controller.faults import FAULT_BITS, FAULT_WORDS, MONITOR_FAULTS, STOPPING_FAULTS
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import COUNTS, ParamLayout, entry_labels, param_ranges, task_parameters
from pcvcc.controller.robot_entries import FixedEntries, robot_fields
from pcvcc.controller.ports import MEMORY_PORTS, STEP_IN, STEP_OUT, port_sizes
from pcvcc.errors import ConfigError
from pcvcc.files import write_if_changed
from pcvcc.locations import work_root
from pcvcc.model import URDF_DIR
from pcvcc.model.arm_kinematics import route
from pcvcc.tasks.log import log_columns
from pcvcc.tasks.world import PLANT_SUBSTEPS, world_layout, world_parameters
from pcvcc.tasks.robots import initial_configuration, robot_for
from pcvcc.tasks.schemes import SCHEMES

FILE_ORDER = ("controller", "plant", "paths")
# A fixed-geometry build is another model (its step differs): "<name>_fixed", never in generated/.
FIXED_SUFFIX = "_fixed"
# Pointer and integer sizes of the LP64 hosts the work figures are quoted for [bytes].
LP64 = dict(pointer=8, casadi_int=4, casadi_real=8)


def work_bytes(rec: dict[str, Any], sizes: dict[str, int] = LP64) -> int:
    """The work a caller gives a function of `rec`'s sizes (its arg and res pointers, iw, w), with
    `sizes` the target's pointer, casadi_int and casadi_real bytes."""
    return ((rec["sz_arg"] + rec["sz_res"]) * sizes["pointer"] + rec["sz_iw"] * sizes["casadi_int"]
            + rec["sz_w"] * sizes["casadi_real"])


@dataclass(frozen=True)
class GenerateReport:
    """What a generation wrote and measured.

    Attributes:
        out_dir: the model's folder, <out>/<name>.
        files: every file of the set, by name.
        written: the files whose content changed (empty when the tree was up to date).
        functions: per generated function: role, file, n_instructions, n_nodes, n_operations,
            sz_arg, sz_res, sz_iw, sz_w and work_bytes (LP64).
        step: the tracking step's name.
        left_out: the tasks whose start the arms cannot take, left out of the task table, and why
            (their runs refuse them with the same words).
    """

    out_dir: Path
    files: tuple[str, ...]
    written: tuple[str, ...]
    functions: dict[str, dict[str, Any]]
    step: str
    left_out: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def step_operations(self) -> int:
        """The tracking step's arithmetic SX operations (instructions less inputs, outputs, constants)."""
        return self.functions[self.step]["n_operations"]

    @property
    def step_work_bytes(self) -> int:
        """The tracking step's work memory per call on LP64 [bytes]: w, iw and the arg/res pointers."""
        return self.functions[self.step]["work_bytes"]

    def text(self) -> str:
        head = f"{'function':28s} {'ops':>6s} {'instr':>6s} {'nodes':>6s} {'arg':>4s} {'res':>4s} {'iw':>4s} {'w':>5s} {'bytes':>6s}"
        lines = [head]
        for name, fn in self.functions.items():
            lines.append(f"{name:28s} {fn['n_operations']:6d} {fn['n_instructions']:6d} {fn['n_nodes']:6d} "
                         f"{fn['sz_arg']:4d} {fn['sz_res']:4d} {fn['sz_iw']:4d} {fn['sz_w']:5d} {fn['work_bytes']:6d}")
        fn = self.functions[self.step]
        lines.append(
            f"{self.step}: {fn['n_operations']} SX operations (n_instructions() = {fn['n_instructions']}, "
            f"less {fn['n_input_reads']} input reads, {fn['n_output_writes']} output writes and "
            f"{fn['n_constants']} constants; n_nodes() = {fn['n_nodes']}); work {fn['work_bytes']} bytes per call "
            f"(w: {fn['sz_w']} doubles = {8 * fn['sz_w']} B, iw: {fn['sz_iw']} ints, arg/res: "
            f"{fn['sz_arg']}+{fn['sz_res']} pointers; LP64)")
        state = f"wrote {len(self.written)} of {len(self.files)} files" if self.written else \
            f"all {len(self.files)} files up to date"
        lines.append(f"{self.out_dir}: {state}")
        lines += [f"left out of the task table: {why}" for why in self.left_out.values()]
        return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# Where things go


def _portable_path(path: Path) -> str:
    """A shipped URDF as "pcvcc:NAME" (machine-independent), any other as its absolute path."""
    path = Path(path).resolve()
    return f"pcvcc:{path.name}" if path.parent == URDF_DIR.resolve() else str(path)


def portable_config(config: Config) -> dict[str, Any]:
    """config.to_dict() without what depends on the machine or the spelling of the source:
    no `source`, shipped URDFs as "pcvcc:NAME", each URDF's SHA-256 (its content is what the
    model is built from), and not how a start was given (a hand target's preferred posture, a
    joint target's offset from the start): the generated tasks' angles are solved."""
    data = config.to_dict()
    data.pop("source", None)
    for task in data["tasks"].values():
        for table, key in (("initial", "seed_l"), ("initial", "seed_r"), ("target", "offset_lp"),
                           ("target", "offset_rp")):
            task[table].pop(key)
    for side in ("left", "right"):
        urdf = Path(getattr(config, side).urdf)
        data[side]["urdf"] = _portable_path(urdf)
        data[side]["urdf_sha256"] = hashlib.sha256(urdf.read_bytes()).hexdigest()
    return data


def is_default_config(config: Config) -> bool:
    """Whether `config` is, in content, the shipped default whose C is committed in generated/."""
    return portable_config(config) == portable_config(load_config(DEFAULT_CONFIG))


def default_generated_root(config: Config) -> Path:
    """Where `pcvcc generate`, `build` and `run --backend c` keep a config's C by default.

    The shipped default config: generated/ in the checkout (committed). Any other config, or the
    default at another rate: build/generated/ (not committed). Both under the current directory
    when pcvcc is not run from a source checkout (pcvcc.locations.work_root).
    """
    root = work_root()
    return root / "generated" if is_default_config(config) else root / "build" / "generated"


# --------------------------------------------------------------------------------------------
# Rendering


def _function_record(f: ca.Function, role: str, unit_file: str, work: dict[str, int]) -> contract.Function:
    """What a generated function is: its role, file, size and work (`work`: its sz_* as its C
    reports them). A staged step (an MX Function that calls its stages) counts its stages' SX
    instructions and names them."""
    stages = functions.called_functions(f)
    ids = [g.instruction_id(k) for g in stages for k in range(g.n_instructions())]
    return contract.Function(
        role=role, file=unit_file, n_instructions=len(ids), n_nodes=sum(g.n_nodes() for g in stages),
        n_operations=functions.operation_count(f), n_input_reads=ids.count(ca.OP_INPUT),
        n_output_writes=ids.count(ca.OP_OUTPUT), n_constants=ids.count(ca.OP_CONST), **work,
        work_bytes=work_bytes(work),
        stages=None if f.is_a("SXFunction") else {g.name(): functions.operation_count(g) for g in stages})


def _step_ports(config: Config, n_params: int, n_memory: int) -> contract.StepPorts:
    """The step's port table (pcvcc.controller.ports) with sizes: what the structs are made of."""
    sizes = port_sizes(config.m, n_params, n_memory)

    def row(p, memory: bool) -> contract.StepPort:
        return contract.StepPort(name=p.name, size=sizes[p.size], unit=p.unit, description=p.description,
                                 memory=memory, default=p.default)

    return contract.StepPorts(
        inputs=tuple(row(p, p.name in MEMORY_PORTS) for p in STEP_IN),
        outputs=tuple(row(p, p.name.endswith("_next") and p.name[:-5] in MEMORY_PORTS) for p in STEP_OUT))


def _floats(values) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(values).ravel())


def _tasks(config: Config, roles: dict[str, functions.Role]) -> tuple[contract.Task, ...]:
    """The task table: each task's start, length, parameters per scheme and path function."""
    idents = functions.task_identifiers(config)
    model = robot_for(config)
    out = []
    for task_name, task in config.tasks.items():
        q0 = initial_configuration(config, task.initial)
        out.append(contract.Task(
            name=task_name, description=task.description, solver=task.solver, duration=task.duration,
            steps=config.periods(task), q0=_floats(q0),
            # both hands' start points r(q0): where the task's path starts (and the FMU's path inputs)
            r0=_floats(model.r(q0)),
            params={s: _floats(task_parameters(config, task, scheme=s)) for s in SCHEMES},
            path_function=roles["path"].functions[task_name].name(), ident=idents[task_name]))
    return tuple(out)


def _plants(config: Config, controller: tuple[int, int]) -> tuple[contract.Plant, ...]:
    """The kinematic plants of the config's table (the C world is the kinematic one: a MuJoCo
    plant runs in Python only, pcvcc.physics), with `controller` the block (offset, size) of p
    that each plant's settings replace."""
    offset, size = controller
    first = next(iter(config.tasks.values()))
    out = []
    for pname, spec in config.plants.items():
        if spec.kind != KINEMATIC:
            continue
        drop = spec.dropout
        out.append(contract.Plant(
            name=pname, description=spec.description, age_min=spec.ages[0], age_max=spec.ages[1],
            age_known=int(spec.age_known), dropout_every=drop.every if drop else 0,
            dropout_min=drop.periods[0] if drop else 0, dropout_max=drop.periods[1] if drop else 0,
            jitter=spec.period_jitter, seed=spec.seed, world=_floats(world_parameters(config, spec)),
            controller=_floats(task_parameters(config, first, settings=spec.controller)[offset:offset + size])))
    return tuple(out)


def _parameters(config: Config, layout: ParamLayout,
                fixed: FixedEntries | None = None) -> tuple[contract.Parameter, ...]:
    """Each field of p with what its entries are, its range (a field a fixed-geometry build
    folded: its values, in words), and for a count its smallest (and largest) value."""
    ranges = param_ranges(config.max_delay_periods)
    labels = entry_labels(config.m)
    folded = robot_fields(layout) if fixed is not None else {}

    def words(name: str) -> str:
        return "the fixed-geometry build's values (pcvcc_fixed_entries)" if name in folded else ranges[name].words()

    return tuple(contract.Parameter(
        **dataclasses.asdict(f), entries=tuple(labels[f.name]),
        count=(contract.Count(min=COUNTS[f.name], max=int(ranges[f.name].hi)) if f.name in COUNTS else None),
        range=words(f.name), min=ranges[f.name].lo, max=ranges[f.name].hi,
        open_min=ranges[f.name].open_lo, open_max=ranges[f.name].open_hi) for f in layout.fields)


def _roles(roles: dict[str, functions.Role]) -> dict[str, contract.Role]:
    ports = lambda ps: tuple(contract.Port(name=p.name, size=p.size) for p in ps)  # noqa: E731
    return {key: contract.Role(functions={label: f.name() for label, f in role.functions.items()},
                               inputs=ports(role.inputs), outputs=ports(role.outputs))
            for key, role in roles.items()}


def _function_records(config: Config, roles: dict[str, functions.Role],
                      work: dict[str, dict[str, int]]) -> dict[str, contract.Function]:
    records = {}
    for file in FILE_ORDER:
        for key in (k for k in roles if functions.ROLE_FILES[k] == file):
            for f in roles[key].functions.values():
                records[f.name()] = _function_record(f, key, f"{config.name}_{file}.c", work[f.name()])
    return records


def _vector_fields(fields) -> tuple[contract.VectorField, ...]:
    return tuple(contract.VectorField(**dataclasses.asdict(f)) for f in fields)


def _fixed_geometry(fixed: FixedEntries | None) -> contract.FixedGeometry | None:
    """The record of what a fixed-geometry build folded (None for the generic build), each value
    in words as the build's precision holds it."""
    if fixed is None:
        return None
    return contract.FixedGeometry(
        fields=robot_fields(fixed.layout),
        entries=tuple(contract.FixedEntry(index=i, label=fixed.label(i), value=v, words=fixed.words(v))
                      for i, v in zip(fixed.indices, fixed.values)))


def resolve(config: Config, roles: dict[str, functions.Role],
            work: dict[str, dict[str, int]], fixed: FixedEntries | None = None) -> contract.Resolved:
    """The fully resolved model (codegen/contract.py): what the JSON holds and the headers are
    rendered from; `work` is each function's sz_* as its C reports them (_work_from_c); `fixed`
    what a fixed-geometry build folded."""
    name = config.name
    layout = ParamLayout.for_arms(config.m)
    memory = memory_layout(config.m, config.max_delay_periods)
    step = roles["step"]
    return contract.Resolved(
        # JSON has no comments: the banner is the first key instead ("_" sorts before letters)
        generated=emit.banner(name, __version__),
        generator=contract.Generator(pcvcc=__version__, casadi=ca.__version__, pinocchio=pin.__version__,
                                     fk_route=route(), casadi_options=emit.casadi_options(config.precision)),
        config=contract.ResolvedConfig.from_dict(portable_config(config), "config"),
        model=contract.Model(name=name, m=config.m, nq=step.inputs[[p.name for p in step.inputs].index("q")].size,
                             n_omega=config.n_omega, np=layout.size, rate_hz=config.rate_hz, period_s=config.period,
                             plant_substeps=PLANT_SUBSTEPS),
        parameters=_parameters(config, layout, fixed),
        step_ports=_step_ports(config, layout.size, memory.size),
        platform=contract.Platform(r_w=config.platform.r_w, a=config.platform.a),
        controller_block=contract.Block(*layout.controller_settings),
        memory=_vector_fields(memory.fields),
        world=_vector_fields(world_layout(config.m).fields),
        plants=_plants(config, layout.controller_settings),
        roles=_roles(roles),
        functions=_function_records(config, roles, work),
        log=contract.Log(columns=tuple(log_columns(config.m))),
        faults=contract.Faults(bits=dict(FAULT_BITS), stopping=STOPPING_FAULTS, latched=MONITOR_FAULTS,
                               words=dict(FAULT_WORDS)),
        schemes=tuple(SCHEMES), solvers=tuple(SOLVERS), tasks=_tasks(config, roles),
        firmware_roles=tuple(k for k in roles if k in functions.FIRMWARE_ROLES),
        simulation_roles=tuple(k for k in roles if k not in functions.FIRMWARE_ROLES),
        simulation_headers=tuple(f"{name}_{file}.h" for file in FILE_ORDER if file != "controller"),
        files=tuple(file_names(name)), fixed_geometry=_fixed_geometry(fixed))


def file_names(name: str) -> list[str]:
    """The fixed file set of model `name`."""
    files = [f"{name}_{file}.{ext}" for file in FILE_ORDER for ext in ("c", "h")]
    return sorted(files + [f"{name}_interface.h", f"{name}_simulation.h", MODEL_HEADER, SIM_HEADER,
                           f"{name}_resolved.json"])


def _check_log_layout(resolved: contract.Resolved) -> None:
    """The generated row writer's row must have log_columns(m)'s entries, or the C backend's log
    would be misread."""
    n = resolved.roles["log"].port_size("outputs", "row")
    if n != len(resolved.log.columns):
        raise ConfigError(f"the generated log row has {n} entries but log_columns(m) has "
                          f"{len(resolved.log.columns)}", value=n)


def _work_from_c(names: list[str], c_text: str) -> dict[str, dict[str, int]]:
    """Each function's work sizes as its C reports them (`<name>_work`): with avoid_stack=False
    the temporaries are the C function's locals, so its w is smaller than the Function's sz_w
    (zero for straight-line SX), and the caller's work array need only be that large."""
    out = {}
    for name in names:
        m = re.search(rf"int {name}_work\(.*?\{{(.*?)\n}}", c_text, re.DOTALL)
        sizes = dict(re.findall(r"if \((sz_\w+)\) \*\1 = (\d+);", m.group(1))) if m else {}
        if set(sizes) != {"sz_arg", "sz_res", "sz_iw", "sz_w"}:
            raise ConfigError(f"cannot read {name}_work's sizes from its generated C", value=name)
        out[name] = {k: int(sizes[k]) for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
    return out


def fixed_geometry_config(config: Config) -> Config:
    """The config of `config`'s fixed-geometry build: the same robot, the model "<name>_fixed"."""
    return dataclasses.replace(config, name=config.name + FIXED_SUFFIX)


def render(config: Config, *, fixed_geometry: bool = False) -> tuple[dict[str, str], contract.Resolved]:
    """Every file of `config`'s set as text, checked, and the resolved data. A task whose start
    its arms cannot take is left out of the task table (pcvcc.config.starts.runnable_config).
    With `fixed_geometry`, the firmware build of model "<name>_fixed": the robot's entries of p
    folded into its steps, its check refusing other values for them (functions.fixed_geometry_roles).

    Raises:
        ConfigError: a task or port name cannot be used in C, no task's start can be taken, or
            the interfaces do not fit the harness.
        BuildError: CasADi's C breaks the firmware rules (see emit.check_c).
        ContractError: a record of the contract is missing a field or holds a value of another type.
    """
    config = runnable_config(config)   # the tasks whose start the arms can take, solved
    if fixed_geometry:
        config = fixed_geometry_config(config)
    name = config.name
    roles = functions.model_roles(config)
    fixed = None
    if fixed_geometry:
        roles, fixed = functions.fixed_geometry_roles(config, roles)
    first = emit.banner(name, __version__)
    files: dict[str, str] = {}
    work: dict[str, dict[str, int]] = {}
    for file in FILE_ORDER:
        fns = [f for key, role in roles.items() if functions.ROLE_FILES[key] == file for f in role.functions.values()]
        stem = f"{name}_{file}"
        # the steps' bodies from our emitter (codegen/schedule.py: CasADi's instructions in an
        # order for the registers); everything else, and the steps' interfaces, CasADi's
        steps = [f.name() for f in roles["step"].functions.values()] if file == "controller" else []
        c_text, h_text = emit.casadi_c(fns, stem, prefix=stem, precision=config.precision,
                                       connected=file == "controller", scheduled=steps)
        work.update(_work_from_c([f.name() for f in fns], c_text))
        files[f"{stem}.c"] = emit.normalise(c_text, first)
        files[f"{stem}.h"] = emit.normalise(h_text, first, guard=f"PCVCC_{stem.upper()}_H")
    resolved = resolve(config, roles, work, fixed)
    _check_log_layout(resolved)
    files[f"{name}_interface.h"] = render_interface_header(resolved, first)
    files[f"{name}_simulation.h"] = render_simulation_header(resolved, first)
    files[MODEL_HEADER] = render_entry_header(resolved, first, "model")
    files[SIM_HEADER] = render_entry_header(resolved, first, "sim")
    files[f"{name}_resolved.json"] = resolved.to_json()
    for fname, text in files.items():
        if fname.endswith((".c", ".h")):
            emit.check_c(text, fname)
    assert sorted(files) == list(resolved.files)
    return files, resolved


# --------------------------------------------------------------------------------------------
# Writing and checking


def generate(config: Config, out_dir: Path | str, *, fixed_geometry: bool = False) -> GenerateReport:
    """Write `config`'s C and resolved JSON into `out_dir`/<config.name>/ (with `fixed_geometry`,
    its fixed-geometry build into `out_dir`/<config.name>_fixed/: see `render`).

    Args:
        config: the resolved config; its rate is the period the steps and plant are built for.
        out_dir: the folder holding one sub-folder per model (e.g. the checkout's generated/).
        fixed_geometry: generate the fixed-geometry firmware build instead.

    Returns:
        The report: files, which changed, and each function's operation count and work size.
    """
    files, resolved = render(config, fixed_geometry=fixed_geometry)
    folder = Path(out_dir).resolve() / resolved.model.name
    folder.mkdir(parents=True, exist_ok=True)
    written = tuple(fname for fname, text in files.items() if write_if_changed(folder / fname, text.encode()))
    return GenerateReport(out_dir=folder, files=tuple(files), written=written,
                          functions={k: f.to_dict() for k, f in resolved.functions.items()},
                          step=resolved.roles["step"].functions["tracking"], left_out=solved_tasks(config)[1])


def _json_keys_differing(old: Path, new: Path) -> str:
    """For the resolved JSON: which top-level sections differ (a "generator" difference alone
    means another casadi or pinocchio version, not another model)."""
    if old.suffix != ".json":
        return ""
    try:
        a, b = json.loads(old.read_text()), json.loads(new.read_text())
    except ValueError:
        return ""
    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    detail = ", ".join(keys)
    if "generator" in keys:
        ga, gb = a.get("generator", {}), b.get("generator", {})
        versions = [f"{k} {ga.get(k)} -> {gb.get(k)}" for k in ("casadi", "pinocchio", "fk_route", "pcvcc")
                    if ga.get(k) != gb.get(k)]
        if versions:
            detail += f"; {', '.join(versions)}"
    return f" in {detail}" if detail else ""


def stale_files(config: Config, out_dir: Path | str, *, fixed_geometry: bool = False) -> list[str]:
    """The files of `out_dir`/<name>/ that a fresh generation would change, add or remove
    (<name>_fixed/ with `fixed_geometry`).

    Generates into a temporary folder and compares byte by byte. Files in the model's folder that
    are not part of the set are reported too (a stale copy would still be compiled).
    """
    folder = Path(out_dir).resolve() / (fixed_geometry_config(config).name if fixed_geometry else config.name)
    with tempfile.TemporaryDirectory(prefix="pcvcc-check-") as tmp:
        fresh = generate(config, tmp, fixed_geometry=fixed_geometry)
        stale = []
        for fname in fresh.files:
            target = folder / fname
            if not target.is_file():
                stale.append(f"{fname} (missing)")
            elif not filecmp.cmp(target, fresh.out_dir / fname, shallow=False):
                stale.append(f"{fname} (differs{_json_keys_differing(target, fresh.out_dir / fname)})")
        if folder.is_dir():
            stale += [f"{p.name} (not generated)" for p in sorted(folder.iterdir())
                      if p.is_file() and p.name not in fresh.files]
    return stale
