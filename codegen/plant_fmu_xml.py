"""The plant FMU's modelDescription.xml (FMI 2.0 or 3.0 Co-Simulation), its FMI 3.0
buildDescription.xml and its wrapper header plant_fmu_config.h, rendered from the plant's variable
layout (codegen/plant_fmu_layout.py) alone. Same inputs, same bytes."""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from pcvcc import __version__
from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen import plant_fmu_layout as pl
from pcvcc.codegen.contract import Resolved, Task
from pcvcc.codegen.fmu_xml import WRAPPERS, _base_units
from pcvcc.codegen.header import MODEL_HEADER, SIM_HEADER
from pcvcc.codegen.templating import c_comment, c_double, c_string

CONFIG_HEADER = "plant_fmu_config.h"
BUILD_DESCRIPTION = "buildDescription.xml"
# firmware_sim/: the runtime, the simulation side and the world the harness steps, the shared FMU
# runtime; firmware_sim/plant_fmu/: the plant's core and the fmu_core.h that names it
FIRMWARE_SOURCES = ("pcvcc_runtime.c", "pcvcc_tasks.c", "pcvcc_world.c", "fmu_common.c")
FIRMWARE_HEADERS = ("pcvcc_runtime.h", "pcvcc_tasks.h", "pcvcc_world.h", "fmu_types.h", "fmu_api.h")
PLANT_SOURCES = ("plant_fmu.c",)
PLANT_HEADERS = ("plant_fmu.h", "fmu_core.h")
# the plant's log categories: the controller's less the fault events it has none of
CATEGORIES = tuple(c for c in fl.LOG_CATEGORIES if c[0] != "EVENTS")


def source_files(resolved: Resolved, fmi: int = 2) -> list[str]:
    """The C files compiled into the binary: the generated plant (and the controller and paths the
    runtime's tables name), the world, the FMU runtime, the plant core and the version's wrapper."""
    name = resolved.model.name
    return [f"{name}_plant.c", f"{name}_controller.c", f"{name}_paths.c", *FIRMWARE_SOURCES, *PLANT_SOURCES,
            WRAPPERS[fmi]]


def header_files(resolved: Resolved) -> list[str]:
    name = resolved.model.name
    return sorted({f"{name}_controller.h", *resolved.simulation_headers, f"{name}_interface.h",
                   f"{name}_simulation.h", MODEL_HEADER, SIM_HEADER, *FIRMWARE_HEADERS, *PLANT_HEADERS,
                   CONFIG_HEADER})


def hand_written(fmi: int = 2) -> dict[str, str]:
    """The files of sources/ that come from firmware_sim/ as they are: name -> path under it."""
    from pcvcc.codegen.fmu_xml import hand_written_path

    out = {f: hand_written_path(f) for f in (WRAPPERS[fmi], "pcvcc_runtime.c", "pcvcc_tasks.c", "fmu_common.c",
                                              "pcvcc_runtime.h", "pcvcc_tasks.h", "fmu_types.h", "fmu_api.h")}
    out.update({"pcvcc_world.c": "world/pcvcc_world.c", "pcvcc_world.h": "world/pcvcc_world.h"})
    out.update({f: f"plant_fmu/{f}" for f in (*PLANT_SOURCES, *PLANT_HEADERS)})
    return out


def render_config_header(resolved: Resolved, fmi: int = 2) -> str:
    """The text of plant_fmu_config.h: the variable table (an X-macro list), GUID, log categories."""
    variables = pl.plant_variables(resolved, fmi)
    index, task = fl.default_task(resolved)
    keys = [key for key, _, _ in CATEGORIES]
    on = set(fl.logging_on_categories(fmi))
    mask = " | ".join(f"(1u << PCVCC_FMU_CAT_{key})" for key, cat, _ in CATEGORIES if cat in on)
    out = [f"/* {resolved.generated} */",
           f"/* {CONFIG_HEADER}: the FMI {fmi}.0 plant FMU's variables, GUID and log categories for its core",
           " * (firmware_sim/plant_fmu/plant_fmu.c), rendered with modelDescription.xml. Data only. */",
           "#ifndef PCVCC_PLANT_FMU_CONFIG_H", "#define PCVCC_PLANT_FMU_CONFIG_H", "",
           f"#include {c_string(SIM_HEADER)}", "",
           _define("PCVCC_FMU_FMI_VERSION", str(fmi)),
           _define("PCVCC_FMU_MODEL_IDENTIFIER", c_string(pl.model_identifier(resolved))),
           _define("PCVCC_FMU_GUID", c_string(pl.plant_guid(resolved, fmi)), "FMI 3.0: the instantiation token"),
           _define("PCVCC_FMU_DEFAULT_TASK", str(index), f"1-based: {task.name}, whose q0 is the start"),
           _define("PCVCC_FMU_NO_LIMIT", c_double(pl.NO_LIMIT), "a velocity limit that never saturates"),
           _define("PCVCC_FMU_INT_MAX", str(pl.INT_MAX)),
           _define("PCVCC_FMU_TIME_TOLERANCE", c_double(fl.TIME_TOLERANCE),
                   "an instant this close to a communication point is at it [periods]"),
           _define("PCVCC_FMU_GRID_PERIODS", c_double(float(fl.GRID_PERIODS))), "",
           _define("PCVCC_FMU_N_CATEGORIES", str(len(keys)))]
    out += [_define(f"PCVCC_FMU_CAT_{key}", str(i)) for i, key in enumerate(keys)]
    out += [_define("PCVCC_FMU_CATEGORIES_LOGGING_ON", f"({mask})"),
            "static const char *const pcvcc_fmu_categories[PCVCC_FMU_N_CATEGORIES] = {"]
    out += [f"  {c_string(cat)}," for _, cat, _ in CATEGORIES]
    out += ["};", "", "/* X(name, type, field, offset, count, access, min, max, range in words) */",
            _define("PCVCC_FMU_N_VARIABLES", str(len(variables))), "#define PCVCC_FMU_VARIABLES(X) \\"]
    for v in variables:
        lo, hi, words = pl.ranges(v)
        out.append(f"  X({c_string(v.name)}, {v.type.upper()}, {v.target}, {v.offset}, {v.count}, {v.access}, "
                   f"{c_double(lo)}, {c_double(hi)}, {c_string(words)}) \\")
    out += ["", "#endif /* PCVCC_PLANT_FMU_CONFIG_H */", ""]
    return "\n".join(out)


def _define(key: str, value: str, comment: str = "") -> str:
    text = f"#define {key} {value}"
    return f"{text.ljust(48)} /* {c_comment(comment)} */" if comment else text


def _number(x: float | int, kind: str) -> str:
    return str(int(x)) if kind != "Real" else c_double(x)


def _attrs(v: fl.Variable) -> tuple[list[str], list[str]]:
    a = quoteattr
    attrs = [f"name={a(v.name)}", f"valueReference=\"{v.vr}\"", f"description={a(v.description)}",
             f"causality=\"{v.causality}\"", f"variability=\"{v.variability}\""]
    inner = [f"unit={a(v.unit)}"] if v.unit else []
    if v.min is not None:
        inner.append(f"min=\"{_number(v.min, v.type)}\"")
    if v.max is not None:
        inner.append(f"max=\"{_number(v.max, v.type)}\"")
    if v.start:
        inner.append(f"start={a(' '.join(_number(x, v.type) for x in v.start))}")
    return attrs, inner


def _head(resolved: Resolved, fmi: int) -> list[str]:
    a = quoteattr
    model = resolved.model
    token = "guid" if fmi == 2 else "instantiationToken"
    description = (f"the simulated plant of model {model.name!r} (servos, sensors, delay line), sampled at "
                   f"h = {model.period_s:g} s, its command taken at t = (k + 1/2) h")
    _, task = fl.default_task(resolved)
    out = ['<?xml version="1.0" encoding="UTF-8"?>', f"<!-- {resolved.generated} -->", "<fmiModelDescription",
           f'  fmiVersion="{fmi}.0"', f"  modelName={a(pl.model_identifier(resolved))}",
           f"  {token}={a(pl.plant_guid(resolved, fmi))}", f"  description={a(description)}",
           f"  generationTool={a('pcvcc ' + resolved.generator.pcvcc)}", f"  version={a(__version__)}",
           '  license="BSD-3-Clause"',
           '  variableNamingConvention="structured"' + ('\n  numberOfEventIndicators="0">' if fmi == 2 else ">")]
    return out, task


def _tail(resolved: Resolved, fmi: int, variables: list[fl.Variable], task: Task) -> list[str]:
    a = quoteattr
    on = set(fl.logging_on_categories(fmi))
    out = ["  <UnitDefinitions>"]
    out += [f"    <Unit name={a(unit)}><BaseUnit{_base_units(unit)}/></Unit>"
            for unit in sorted({v.unit for v in variables if v.unit})]
    out += ["  </UnitDefinitions>", "  <LogCategories>"]
    for _, cat, text in CATEGORIES:
        when = "on from instantiation with loggingOn" if cat in on else "on only when SetDebugLogging enables it"
        out.append(f"    <Category name={a(cat)} description={a(f'{text} ({when})')}/>")
    out += ["  </LogCategories>", f"  <DefaultExperiment startTime=\"0.0\" stopTime={a(c_double(task.duration))} "
            f"stepSize={a(c_double(resolved.model.period_s / 2))}/>"]
    return out


def _fmi2(resolved: Resolved) -> str:
    variables = pl.plant_variables(resolved, 2)
    a = quoteattr
    out, task = _head(resolved, 2)
    out += ["  <CoSimulation", f"    modelIdentifier={a(pl.model_identifier(resolved))}",
            '    needsExecutionTool="false"', '    canHandleVariableCommunicationStepSize="true"',
            '    canInterpolateInputs="false"', '    maxOutputDerivativeOrder="0"',
            '    canRunAsynchronuously="false"', '    canBeInstantiatedOnlyOncePerProcess="false"',
            '    canNotUseMemoryManagementFunctions="false"', '    canGetAndSetFMUstate="true"',
            '    canSerializeFMUstate="true"', '    providesDirectionalDerivative="false">', "    <SourceFiles>"]
    out += [f"      <File name={a(f)}/>" for f in source_files(resolved, 2)]
    out += ["    </SourceFiles>", "  </CoSimulation>"]
    out += _tail(resolved, 2, variables, task)
    out.append("  <ModelVariables>")
    for v in variables:
        attrs, inner = _attrs(v)
        out += [f"    <!-- {v.vr + 1} -->", f"    <ScalarVariable {' '.join(attrs)}>",
                f"      <{v.type}{' ' + ' '.join(inner) if inner else ''}/>", "    </ScalarVariable>"]
    # the outputs change only at actuation instants: no direct dependency on the command; at
    # initialization they are the first reading, of the parameters
    outs = [v.vr + 1 for v in fl.outputs(variables)]
    params = " ".join(str(v.vr + 1) for v in variables if v.causality == "parameter")
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f"      <Unknown index=\"{i}\" dependencies=\"\"/>" for i in outs]
    out += ["    </Outputs>", "    <InitialUnknowns>"]
    out += [f"      <Unknown index=\"{i}\" dependencies=\"{params}\"/>" for i in outs]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


def _fmi3(resolved: Resolved) -> str:
    variables = pl.plant_variables(resolved, 3)
    a = quoteattr
    out, task = _head(resolved, 3)
    out += ["  <CoSimulation", f"    modelIdentifier={a(pl.model_identifier(resolved))}",
            '    needsExecutionTool="false"', '    canBeInstantiatedOnlyOncePerProcess="false"',
            '    canGetAndSetFMUState="true"', '    canSerializeFMUState="true"',
            '    providesDirectionalDerivatives="false"', '    providesAdjointDerivatives="false"',
            '    providesPerElementDependencies="false"', '    canHandleVariableCommunicationStepSize="true"',
            f"    fixedInternalStepSize={a(c_double(resolved.model.period_s))}",
            '    maxOutputDerivativeOrder="0"', '    providesIntermediateUpdate="false"',
            '    mightReturnEarlyFromDoStep="false"', '    canReturnEarlyAfterIntermediateUpdate="false"',
            '    hasEventMode="false"', '    providesEvaluateDiscreteStates="false"/>']
    out += _tail(resolved, 3, variables, task)
    out.append("  <ModelVariables>")
    for v in variables:
        attrs, inner = _attrs(v)
        element = fl.FMI3_TYPE_NAMES[v.type]
        body = " ".join(attrs + inner)
        if v.count > 1:
            out += [f"    <{element} {body}>", f"      <Dimension start=\"{v.count}\"/>", f"    </{element}>"]
        else:
            out.append(f"    <{element} {body}/>")
    params = " ".join(str(v.vr) for v in variables if v.causality == "parameter")
    out += ["  </ModelVariables>", "  <ModelStructure>"]
    out += [f"    <Output valueReference=\"{v.vr}\" dependencies=\"\"/>" for v in fl.outputs(variables)]
    out += [f"    <InitialUnknown valueReference=\"{v.vr}\" dependencies=\"{params}\"/>"
            for v in fl.outputs(variables)]
    out += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


def render_model_description(resolved: Resolved, fmi: int = 2) -> str:
    fl.check_fmi(fmi)
    return _fmi2(resolved) if fmi == 2 else _fmi3(resolved)


def render_build_description(resolved: Resolved) -> str:
    a = quoteattr
    out = ['<?xml version="1.0" encoding="UTF-8"?>', f"<!-- {resolved.generated} -->",
           '<fmiBuildDescription fmiVersion="3.0">',
           f"  <BuildConfiguration modelIdentifier={a(pl.model_identifier(resolved))}>",
           '    <SourceFileSet language="C99">']
    out += [f"      <SourceFile name={a(f)}/>" for f in source_files(resolved, 3)]
    out += ["    </SourceFileSet>", "  </BuildConfiguration>", "</fmiBuildDescription>", ""]
    return "\n".join(out)
