"""The controller and the plant as one system: `pcvcc export-ssp` writes <name>.ssp (SSP 1.0: a
zip with SystemStructure.ssd, the two FMI 2.0 FMUs under resources/ and an SSV parameter set per
plant of the config), for any SSP engine to run with no code of its own (libcosim's
`from_ssp_file`, fmpy's `simulate_ssp`).

The system: plant.q_meas, plant.seq, plant.age -> controller.q, seq, age; controller.omega ->
plant.omega. The controller runs the task's generated path (the start value of its parameter `task`, which
the controller FMU is exported with: libcosim reads no FMI 2.0 Enumeration), the task's
parameters p with the chosen plant's block of what the law is told (the harness's rule); the
plant FMU gets the plant's settings and the task's start q0. The SSD binds the chosen plant's
values to each component inline (libcosim reads those); resources/<plant>.ssv holds each plant's,
named system-wide (controller.x, plant.y: fmpy's simulate_ssp takes one as parameter_set).

The default experiment: step h/2 from -h/2 to the task's duration. Both engines are Jacobi
masters (each FMU gets the others' outputs of the previous communication point), and the plant
FMU takes its command at t = (k + 1/2) h (firmware_sim/plant_fmu/plant_fmu.h), so at h/2 the loop
is the harness's: read at t_k, step at t_k, the command over [t_k, t_k+1]. The start half a period
early lets the first reading reach the controller before its first step at t = 0 (an engine's
connections start from zero, fmpy's, or from the values of initialization mode).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import zipfile

from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen import plant_fmu_layout as pl
from pcvcc.codegen.fmu_export import ZIP_TIME, export_fmu
from pcvcc.codegen.contract import Plant as PlantEntry, Resolved, Task
from pcvcc.codegen.templating import c_double
from pcvcc.codegen.plant_fmu import export_plant_fmu
from pcvcc.config.schema import Config
from pcvcc.config.starts import solved_task
from pcvcc.errors import ConfigError
from pcvcc.files import atomic_path
from pcvcc.locations import work_root

NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')
OSP_NS = 'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"'
CONTROLLER, PLANT = "controller", "plant"
CONNECTIONS_SCALAR = (("seq", "seq", "Integer"), ("age", "age", "Real"))


def _ssv_value(kind: str, value: float | int) -> str:
    return f'<ssv:Integer value="{int(value)}"/>' if kind == "Integer" else f'<ssv:Real value="{c_double(value)}"/>'


def controller_values(resolved: Resolved, task: str, plant: PlantEntry) -> list[tuple[str, str, float]]:
    """(name, type, value) of the controller FMU's parameters for `task` on `plant` (the task's
    parameters with the plant's block of what the law is told, as the harness sets them)."""
    entry = next(t for t in resolved.tasks if t.name == task)
    p = list(entry.params["pcvcc"])
    block = resolved.controller_block
    p[block.offset:block.offset + block.size] = plant.controller
    out = []
    for v in fl.fmu_variables(resolved, 2):
        if v.target == "P":
            out.append((v.name, v.type, p[v.offset]))
    return out


def plant_values(resolved: Resolved, config: Config, plant: PlantEntry, q0) -> list[tuple[str, str, float]]:
    """(name, type, value) of the plant FMU's parameters for `plant` started at q0."""
    from pcvcc.tasks.world import world_layout

    spec = config.plant(plant.name)
    w = world_layout(config.m).unpack(list(plant.world))
    n = config.n_omega
    lag = list(spec.lag_s or (0.0,) * n)
    values: dict[str, list] = {"q0": list(q0), "lag": lag, "vel_limit": list(w["vel_limit"]),
                               "accel_limit": list(w["accel"]), "encoder": list(w["enc_res"]),
                               "noise": list(w["noise"])}
    scalars = {"age_min": plant.age_min, "age_max": plant.age_max, "age_known": plant.age_known,
               "dropout_every": plant.dropout_every, "dropout_min": plant.dropout_min,
               "dropout_max": plant.dropout_max, "jitter": plant.jitter, "seed": plant.seed,
               "slip": float(w["slip"][0]), "odometry": int(w["odometry"][0])}
    out = []
    for v in pl.plant_variables(resolved, 2):
        if v.causality != "parameter":
            continue
        base = v.name.split("[")[0]
        value = values[base][v.offset] if base in values else scalars[base]
        out.append((v.name, v.type, value))
    return out


def _bindings(values: list[tuple[str, str, float]], indent: str) -> list[str]:
    a = quoteattr
    out = [f"{indent}<ssd:ParameterBindings>", f"{indent}  <ssd:ParameterBinding>",
           f"{indent}    <ssd:ParameterValues>", f"{indent}      <ssv:ParameterSet version=\"1.0\" name=\"values\">",
           f"{indent}        <ssv:Parameters>"]
    out += [f"{indent}          <ssv:Parameter name={a(n)}>{_ssv_value(k, x)}</ssv:Parameter>" for n, k, x in values]
    return out + [f"{indent}        </ssv:Parameters>", f"{indent}      </ssv:ParameterSet>",
                  f"{indent}    </ssd:ParameterValues>", f"{indent}  </ssd:ParameterBinding>",
                  f"{indent}</ssd:ParameterBindings>"]


def _connectors(pairs: list[tuple[str, str, str]], indent: str) -> list[str]:
    a = quoteattr
    out = [f"{indent}<ssd:Connectors>"]
    out += [f"{indent}  <ssd:Connector name={a(n)} kind=\"{kind}\"><ssc:{t}/></ssd:Connector>" for n, kind, t in pairs]
    return out + [f"{indent}</ssd:Connectors>"]


def render_ssd(resolved: Resolved, name: str, task: Task, ctl: list, plant: list) -> str:
    """SystemStructure.ssd of the system, the chosen plant's values bound inline."""
    a = quoteattr
    model = resolved.model
    nq, n = model.nq, model.n_omega
    h = model.period_s
    q_names = [v.name for v in pl.plant_variables(resolved, 2) if v.target == "Q_MEAS"]
    c_q = [v.name for v in fl.fmu_variables(resolved, 2) if v.target == "Q"]
    omega = [v.name for v in fl.fmu_variables(resolved, 2) if v.target == "OMEGA"]
    p_omega = [v.name for v in pl.plant_variables(resolved, 2) if v.target == "OMEGA"]
    assert len(q_names) == len(c_q) == nq and len(omega) == len(p_omega) == n
    links = [(PLANT, q, CONTROLLER, c) for q, c in zip(q_names, c_q)]
    links += [(PLANT, s, CONTROLLER, d) for s, d, _ in CONNECTIONS_SCALAR]
    links += [(CONTROLLER, o, PLANT, p) for o, p in zip(omega, p_omega)]
    c_conn = [(c, "input", "Real") for c in c_q] + [("seq", "input", "Integer"), ("age", "input", "Real")]
    c_conn += [(o, "output", "Real") for o in omega]
    p_conn = [(q, "output", "Real") for q in q_names] + [("seq", "output", "Integer"), ("age", "output", "Real")]
    p_conn += [(o, "input", "Real") for o in p_omega]
    # the true state and hand points, unconnected: what an engine records (fmpy's results hold connectors)
    p_conn += [(v.name, "output", "Real") for v in pl.plant_variables(resolved, 2) if v.target in ("Q", "R")]
    out = ['<?xml version="1.0" encoding="UTF-8"?>', f"<!-- {resolved.generated} -->",
           f"<ssd:SystemStructureDescription {NS} {OSP_NS} version=\"1.0\" name={a(name)}>",
           f"  <ssd:System name={a(name)} description={a('the controller of model ' + model.name + ' on its plant')}>",
           "    <ssd:Elements>",
           f"      <ssd:Component name=\"{CONTROLLER}\" type=\"application/x-fmu-sharedlibrary\" "
           f"source=\"resources/{CONTROLLER}.fmu\">"]
    out += _connectors(c_conn, "        ") + _bindings(ctl, "        ")
    out += ["      </ssd:Component>",
            f"      <ssd:Component name=\"{PLANT}\" type=\"application/x-fmu-sharedlibrary\" "
            f"source=\"resources/{PLANT}.fmu\">"]
    out += _connectors(p_conn, "        ") + _bindings(plant, "        ")
    out += ["      </ssd:Component>", "    </ssd:Elements>", "    <ssd:Connections>"]
    out += [f"      <ssd:Connection startElement=\"{s}\" startConnector={a(sc)} endElement=\"{e}\" "
            f"endConnector={a(ec)}/>" for s, sc, e, ec in links]
    out += ["    </ssd:Connections>", "  </ssd:System>",
            f"  <ssd:DefaultExperiment startTime={a(c_double(-h / 2))} stopTime={a(c_double(task.duration))}>",
            "    <ssd:Annotations>", '      <ssc:Annotation type="com.opensimulationplatform">',
            f"        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize={a(c_double(h / 2))}/></osp:Algorithm>",
            "      </ssc:Annotation>", "    </ssd:Annotations>", "  </ssd:DefaultExperiment>",
            "</ssd:SystemStructureDescription>", ""]
    return "\n".join(out)


def render_ssv(resolved: Resolved, plant_name: str, ctl: list, plant: list) -> str:
    """resources/<plant>.ssv: the plant's parameter set, names system-wide (component.variable)."""
    a = quoteattr
    out = ['<?xml version="1.0" encoding="UTF-8"?>', f"<!-- {resolved.generated} -->",
           f"<ssv:ParameterSet {NS} version=\"1.0\" name={a(plant_name)}>", "  <ssv:Parameters>"]
    out += [f"    <ssv:Parameter name={a(comp + '.' + n)}>{_ssv_value(k, x)}</ssv:Parameter>"
            for comp, values in ((CONTROLLER, ctl), (PLANT, plant)) for n, k, x in values]
    return "\n".join(out + ["  </ssv:Parameters>", "</ssv:ParameterSet>", ""])


def export_ssp(config: Config, gen_dir: Path, out: Path, *, task: str, plant: str,
               fmu_dir: Path | None = None) -> Path:
    """Write the system's .ssp to `out` (the FMUs exported into `fmu_dir`, default build/fmu, or
    reused there when up to date).

    Raises:
        ConfigError: an unknown task or plant, a task whose start the arms cannot take, or a plant
            whose kind the plant FMU is not (MuJoCo).
        BuildError: what exporting the FMUs raises.
    """
    if task in config.tasks:
        solved_task(config, task)   # a task left out of the generated table for its start says why
    resolved = Resolved.load(gen_dir / f"{gen_dir.name}_resolved.json")
    tasks = {t.name: t for t in resolved.tasks}
    if task not in tasks:
        raise ConfigError(f"unknown task {task!r}", value=task, allowed=sorted(tasks))
    plants = {p.name: p for p in resolved.plants}
    if plant not in plants:
        raise ConfigError(f"plant {plant!r} is not one the plant FMU runs (kinematic plants of the config)",
                          value=plant, allowed=sorted(plants))
    # the task is the start value of the controller's parameter task: libcosim reads no FMI 2.0 Enumeration
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else work_root() / "build" / "fmu"
    ctl_fmu = export_fmu(gen_dir, fmu_dir / f"{gen_dir.name}-{task}.fmu", fmi=2, task=task)
    plant_fmu = export_plant_fmu(gen_dir, fmu_dir / f"{gen_dir.name}-plant.fmu", fmi=2)
    q0 = tasks[task].q0
    members = {f"resources/{CONTROLLER}.fmu": ctl_fmu.path.read_bytes(),
               f"resources/{PLANT}.fmu": plant_fmu.path.read_bytes()}
    for name, entry in plants.items():
        members[f"resources/{name}.ssv"] = render_ssv(resolved, name, controller_values(resolved, task, entry),
                                                      plant_values(resolved, config, entry, q0)).encode()
    chosen = plants[plant]
    members["SystemStructure.ssd"] = render_ssd(resolved, out.stem, tasks[task],
                                                controller_values(resolved, task, chosen),
                                                plant_values(resolved, config, chosen, q0)).encode()
    with atomic_path(out) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for arcname in sorted(members):
                info = zipfile.ZipInfo(arcname, date_time=ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, members[arcname])
    return out
