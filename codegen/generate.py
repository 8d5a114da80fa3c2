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
from pcvcc.codegen import emit, functions
from pcvcc.codegen.header import (MODEL_HEADER, SIM_HEADER, render_entry_header, render_interface_header,
                                  render_simulation_header)
from pcvcc.config import DEFAULT_CONFIG, load_config
from pcvcc.config.schema import KINEMATIC, SOLVERS, Config
from pcvcc.controller.faults import FAULT_BITS, FAULT_WORDS, MONITOR_FAULTS, STOPPING_FAULTS
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import COUNTS, ParamLayout, entry_labels, param_ranges, task_parameters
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
    """

    out_dir: Path
    files: tuple[str, ...]
    written: tuple[str, ...]
    functions: dict[str, dict[str, Any]]
    step: str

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
        return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# Where things go


def _portable_path(path: Path) -> str:
    """A shipped URDF as "pcvcc:NAME" (machine-independent), any other as its absolute path."""
    path = Path(path).resolve()
    return f"pcvcc:{path.name}" if path.parent == URDF_DIR.resolve() else str(path)


def portable_config(config: Config) -> dict[str, Any]:
    """config.to_dict() without what depends on the machine or the spelling of the source:
    no `source`, shipped URDFs as "pcvcc:NAME", and each URDF's SHA-256 (its content is what
    the model is built from)."""
    data = config.to_dict()
    data.pop("source", None)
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


def _function_record(f: ca.Function, role: str, unit_file: str) -> dict[str, Any]:
    """What a generated function is: its role, file and size. A staged step (an MX Function that
    calls its stages) counts its stages' SX instructions and names them."""
    stages = functions.called_functions(f)
    ids = [g.instruction_id(k) for g in stages for k in range(g.n_instructions())]
    rec = dict(role=role, file=unit_file, n_instructions=len(ids), n_nodes=sum(g.n_nodes() for g in stages),
               n_operations=functions.operation_count(f), n_input_reads=ids.count(ca.OP_INPUT),
               n_output_writes=ids.count(ca.OP_OUTPUT), n_constants=ids.count(ca.OP_CONST))
    if not f.is_a("SXFunction"):
        rec["stages"] = {g.name(): functions.operation_count(g) for g in stages}
    return rec  # the work sizes come from the generated C (_work_from_c)


def _step_ports(config: Config, n_params: int, n_memory: int) -> dict[str, Any]:
    """The step's port table (pcvcc.controller.ports) with sizes: what the structs are made of."""
    sizes = port_sizes(config.m, n_params, n_memory)
    row = lambda p, memory: dict(name=p.name, size=sizes[p.size], unit=p.unit, description=p.description,  # noqa: E731
                                 memory=memory, default=p.default)
    return dict(inputs=[row(p, p.name in MEMORY_PORTS) for p in STEP_IN],
                outputs=[row(p, p.name.endswith("_next") and p.name[:-5] in MEMORY_PORTS) for p in STEP_OUT])


def resolve(config: Config, roles: dict[str, functions.Role]) -> dict[str, Any]:
    """The fully resolved model as plain data: what the JSON holds and the header is rendered from."""
    name = config.name
    layout = ParamLayout.for_arms(config.m)
    memory = memory_layout(config.m, config.max_delay_periods)
    ranges = param_ranges(config.max_delay_periods)
    idents = functions.task_identifiers(config)
    fn_records = {}
    for file in FILE_ORDER:
        for key in (k for k in roles if functions.ROLE_FILES[k] == file):
            for f in roles[key].functions.values():
                fn_records[f.name()] = _function_record(f, key, f"{name}_{file}.c")
    model = robot_for(config)
    tasks = []
    for task_name, task in config.tasks.items():
        q0 = initial_configuration(config, task.initial)
        tasks.append(dict(
            name=task_name, description=task.description, solver=task.solver, duration=task.duration,
            steps=config.periods(task), q0=[float(v) for v in q0],
            # both hands' start points r(q0): where the task's path starts (and the FMU's path inputs)
            r0=[float(v) for v in np.asarray(model.r(q0)).ravel()],
            params={s: [float(v) for v in task_parameters(config, task, scheme=s)] for s in SCHEMES},
            path_function=roles["path"].functions[task_name].name(), ident=idents[task_name]))
    ctl_offset, ctl_size = layout.controller_settings
    labels = entry_labels(config.m)
    first = next(iter(config.tasks.values()))
    # the C world is the kinematic one: a MuJoCo plant runs in Python only (pcvcc.physics)
    plants = [dict(name=pname, description=spec.description, age_min=spec.ages[0], age_max=spec.ages[1],
                   age_known=int(spec.age_known), dropout_every=spec.dropout.every if spec.dropout else 0,
                   dropout_min=spec.dropout.periods[0] if spec.dropout else 0,
                   dropout_max=spec.dropout.periods[1] if spec.dropout else 0, jitter=spec.period_jitter,
                   seed=spec.seed,
                   world=[float(v) for v in world_parameters(config, spec)],
                   controller=[float(v) for v in task_parameters(config, first, settings=spec.controller)
                               [ctl_offset:ctl_offset + ctl_size]])
              for pname, spec in config.plants.items() if spec.kind == KINEMATIC]
    step = roles["step"]
    ports = lambda ps: [dict(name=p.name, size=p.size) for p in ps]  # noqa: E731
    resolved = dict(
        # JSON has no comments: the banner is the first key instead ("_" sorts before letters)
        _generated=emit.banner(name, __version__),
        generator=dict(pcvcc=__version__, casadi=ca.__version__, pinocchio=pin.__version__, fk_route=route(),
                       casadi_options=emit.casadi_options(config.precision)),
        config=portable_config(config),
        model=dict(name=name, m=config.m, nq=step.inputs[[p.name for p in step.inputs].index("q")].size,
                   n_omega=config.n_omega, np=layout.size, rate_hz=config.rate_hz, period_s=config.period,
                   plant_substeps=PLANT_SUBSTEPS),
        # each field with what its entries are, and for a count its smallest (and largest) value
        parameters=[dict(dataclasses.asdict(f), entries=list(labels[f.name]),
                         count=(dict(min=COUNTS[f.name], max=int(ranges[f.name].hi)) if f.name in COUNTS else None),
                         range=ranges[f.name].words(),
                         min=ranges[f.name].lo, max=ranges[f.name].hi, open_min=ranges[f.name].open_lo,
                         open_max=ranges[f.name].open_hi)
                    for f in layout.fields],
        step_ports=_step_ports(config, layout.size, memory.size),
        platform=dict(r_w=config.platform.r_w, a=config.platform.a),
        controller_block=dict(offset=ctl_offset, size=ctl_size),
        memory=[dataclasses.asdict(f) for f in memory.fields],
        world=[dataclasses.asdict(f) for f in world_layout(config.m).fields],
        plants=plants,
        roles={key: dict(functions={label: f.name() for label, f in role.functions.items()},
                         inputs=ports(role.inputs), outputs=ports(role.outputs))
               for key, role in roles.items()},
        functions=fn_records,
        log=dict(columns=log_columns(config.m)),
        faults=dict(bits=dict(FAULT_BITS), stopping=STOPPING_FAULTS, latched=MONITOR_FAULTS, words=dict(FAULT_WORDS)),
        schemes=list(SCHEMES), solvers=list(SOLVERS), tasks=tasks,
        firmware_roles=[k for k in roles if k in functions.FIRMWARE_ROLES],
        simulation_roles=[k for k in roles if k not in functions.FIRMWARE_ROLES],
        simulation_headers=[f"{name}_{file}.h" for file in FILE_ORDER if file != "controller"],
        files=file_names(name))
    return resolved


def file_names(name: str) -> list[str]:
    """The fixed file set of model `name`."""
    files = [f"{name}_{file}.{ext}" for file in FILE_ORDER for ext in ("c", "h")]
    return sorted(files + [f"{name}_interface.h", f"{name}_simulation.h", MODEL_HEADER, SIM_HEADER,
                           f"{name}_resolved.json"])


def _check_log_layout(resolved: dict[str, Any]) -> None:
    """The generated row writer's row must have log_columns(m)'s entries, or the C backend's log
    would be misread."""
    n = next(p["size"] for p in resolved["roles"]["log"]["outputs"] if p["name"] == "row")
    if n != len(resolved["log"]["columns"]):
        raise ConfigError(f"the generated log row has {n} entries but log_columns(m) has "
                          f"{len(resolved['log']['columns'])}", value=n)


def _work_from_c(records: dict[str, dict[str, Any]], names: list[str], c_text: str) -> None:
    """Each function's work sizes as its C reports them (`<name>_work`): with avoid_stack=False
    the temporaries are the C function's locals, so its w is smaller than the Function's sz_w
    (zero for straight-line SX), and the caller's work array need only be that large."""
    for name in names:
        m = re.search(rf"int {name}_work\(.*?\{{(.*?)\n}}", c_text, re.DOTALL)
        sizes = dict(re.findall(r"if \((sz_\w+)\) \*\1 = (\d+);", m.group(1))) if m else {}
        if set(sizes) != {"sz_arg", "sz_res", "sz_iw", "sz_w"}:
            raise ConfigError(f"cannot read {name}_work's sizes from its generated C", value=name)
        rec = records[name]
        rec.update({k: int(v) for k, v in sizes.items()})
        rec["work_bytes"] = work_bytes(rec)


def render(config: Config) -> tuple[dict[str, str], dict[str, Any]]:
    """Every file of `config`'s set as text, checked, and the resolved data.

    Raises:
        ConfigError: a task or port name cannot be used in C, or the interfaces do not fit the harness.
        BuildError: CasADi's C breaks the firmware rules (see emit.check_c).
    """
    name = config.name
    roles = functions.model_roles(config)
    resolved = resolve(config, roles)
    _check_log_layout(resolved)
    first = emit.banner(name, __version__)
    files: dict[str, str] = {}
    for file in FILE_ORDER:
        fns = [f for key, role in roles.items() if functions.ROLE_FILES[key] == file for f in role.functions.values()]
        stem = f"{name}_{file}"
        # the steps' bodies from our emitter (codegen/schedule.py: CasADi's instructions in an
        # order for the registers); everything else, and the steps' interfaces, CasADi's
        steps = [f.name() for f in roles["step"].functions.values()] if file == "controller" else []
        c_text, h_text = emit.casadi_c(fns, stem, prefix=stem, precision=config.precision,
                                       connected=file == "controller", scheduled=steps)
        _work_from_c(resolved["functions"], [f.name() for f in fns], c_text)
        files[f"{stem}.c"] = emit.normalise(c_text, first)
        files[f"{stem}.h"] = emit.normalise(h_text, first, guard=f"PCVCC_{stem.upper()}_H")
    files[f"{name}_interface.h"] = render_interface_header(resolved, first)
    files[f"{name}_simulation.h"] = render_simulation_header(resolved, first)
    files[MODEL_HEADER] = render_entry_header(resolved, first, "model")
    files[SIM_HEADER] = render_entry_header(resolved, first, "sim")
    files[f"{name}_resolved.json"] = json.dumps(resolved, indent=2, sort_keys=True) + "\n"
    for fname, text in files.items():
        if fname.endswith((".c", ".h")):
            emit.check_c(text, fname)
    assert sorted(files) == resolved["files"]
    return files, resolved


# --------------------------------------------------------------------------------------------
# Writing and checking


def generate(config: Config, out_dir: Path | str) -> GenerateReport:
    """Write `config`'s C and resolved JSON into `out_dir`/<config.name>/.

    Args:
        config: the resolved config; its rate is the period the steps and plant are built for.
        out_dir: the folder holding one sub-folder per model (e.g. the checkout's generated/).

    Returns:
        The report: files, which changed, and each function's operation count and work size.
    """
    files, resolved = render(config)
    folder = Path(out_dir).resolve() / config.name
    folder.mkdir(parents=True, exist_ok=True)
    written = tuple(fname for fname, text in files.items() if write_if_changed(folder / fname, text.encode()))
    return GenerateReport(out_dir=folder, files=tuple(files), written=written, functions=resolved["functions"],
                          step=resolved["roles"]["step"]["functions"]["tracking"])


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


def stale_files(config: Config, out_dir: Path | str) -> list[str]:
    """The files of `out_dir`/<name>/ that a fresh generation would change, add or remove.

    Generates into a temporary folder and compares byte by byte. Files in the model's folder that
    are not part of the set are reported too (a stale copy would still be compiled).
    """
    folder = Path(out_dir).resolve() / config.name
    with tempfile.TemporaryDirectory(prefix="pcvcc-check-") as tmp:
        fresh = generate(config, tmp)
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
