"""The FMU's modelDescription.xml (FMI 2.0 or FMI 3.0 Co-Simulation) and, for FMI 3.0, its
sources/buildDescription.xml, rendered from the variable layout (codegen/fmu_layout.py) alone.

Same inputs, same bytes: no date, attributes in a fixed order. The capability flags say what the
wrapper does (firmware_sim/fmu/pcvcc_fmu.h): any communication step size (the controller steps at
its own sample instants inside a doStep), no input interpolation, no output derivatives, FMU
state get/set and serialisation, several instances per process.
"""

from __future__ import annotations

from typing import Any
from xml.sax.saxutils import quoteattr

from pcvcc import __version__
from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen.fmu_header import CONFIG_HEADER
from pcvcc.codegen.header import MODEL_HEADER, SIM_HEADER, c_double

WRAPPERS = {2: "fmu2.c", 3: "fmu3.c"}
# firmware_sim/'s runtime (the harness's too), its simulation side (the tasks' paths) and the FMU core
# and the FMU runtime every model shares (fmu_common.c, fmu_types.h, fmu_api.h; fmu_core.h names the model)
CORE_SOURCES = ("pcvcc_runtime.c", "pcvcc_tasks.c", "pcvcc_fmu.c", "fmu_common.c")
CORE_HEADERS = ("pcvcc_runtime.h", "pcvcc_tasks.h", "pcvcc_fmu.h", "fmu_core.h", "fmu_types.h", "fmu_api.h")
# the firmware_sim/ folder (product) each of them comes from; sources/ holds them side by side
PRODUCT_OF = {"pcvcc_runtime": "runtime", "pcvcc_tasks": "world", "pcvcc_fmu": "fmu", "fmu2": "fmu", "fmu3": "fmu",
              "fmu_common": "fmu", "fmu_core": "fmu", "fmu_types": "fmu", "fmu_api": "fmu"}
BUILD_DESCRIPTION = "buildDescription.xml"


def source_files(resolved: dict[str, Any], fmi: int = 2) -> list[str]:
    """The C files compiled into the FMU's binary: the generated controller and paths (the plant is
    the master's business), the runtime and its simulation side, the FMU core and the version's
    wrapper."""
    name = resolved["model"]["name"]
    return [f"{name}_controller.c", f"{name}_paths.c", *CORE_SOURCES, WRAPPERS[fmi]]


def header_files(resolved: dict[str, Any]) -> list[str]:
    """The headers that sources/ also holds: the model's generated ones, the runtime's and the
    core's, and the rendered pcvcc_fmu_config.h."""
    name = resolved["model"]["name"]
    return sorted([f"{name}_controller.h", *resolved["simulation_headers"], f"{name}_interface.h",
                   f"{name}_simulation.h", MODEL_HEADER, SIM_HEADER, *CORE_HEADERS, CONFIG_HEADER])


def hand_written_files(fmi: int = 2) -> tuple[str, ...]:
    """The files of sources/ that come from firmware_sim/ as they are."""
    return (WRAPPERS[fmi], *CORE_SOURCES, *CORE_HEADERS)


def hand_written_path(fname: str) -> str:
    """Where a file of hand_written_files() lives under firmware_sim/: <product>/<fname>."""
    return f"{PRODUCT_OF[fname.rsplit('.', 1)[0]]}/{fname}"


def _number(x: float | int, kind: str) -> str:
    return str(int(x)) if kind != "Real" else c_double(x)


def _header(resolved: dict[str, Any], fmi: int) -> list[str]:
    model = resolved["model"]
    gen = resolved["generator"]
    a = quoteattr
    description = (f"PCVCC velocity controller of model {model['name']!r} (DNN solver), a sampled controller "
                   f"stepping at t = k h, h = {model['period_s']:g} s")
    tool = f"pcvcc {gen['pcvcc']} (CasADi {gen['casadi']}, Pinocchio {gen['pinocchio']})"
    token = "guid" if fmi == 2 else "instantiationToken"
    return ['<?xml version="1.0" encoding="UTF-8"?>',
            f"<!-- {resolved['_generated']} -->",
            "<fmiModelDescription",
            f'  fmiVersion="{fmi}.0"',
            f"  modelName={a(fl.model_identifier(resolved))}",
            f"  {token}={a(fl.fmu_guid(resolved, fmi))}",
            f"  description={a(description)}",
            f"  generationTool={a(tool)}",
            f"  version={a(__version__)}",
            '  license="BSD-3-Clause"',
            '  variableNamingConvention="structured"' + ('\n  numberOfEventIndicators="0">' if fmi == 2 else ">")]


def _units(variables: list[fl.Variable], indent: str) -> list[str]:
    a = quoteattr
    out = [f"{indent}<UnitDefinitions>"]
    for unit in sorted({v.unit for v in variables if v.unit}):
        exps = " ".join(f"{k}={a(str(e))}" for k, e in sorted(fl.SI_UNITS[unit].items()))
        out.append(f"{indent}  <Unit name={a(unit)}><BaseUnit{' ' + exps if exps else ''}/></Unit>")
    return out + [f"{indent}</UnitDefinitions>"]


def _categories_and_experiment(resolved: dict[str, Any], fmi: int) -> list[str]:
    a = quoteattr
    on = set(fl.logging_on_categories(fmi))
    out = ["  <LogCategories>"]
    for _, cat, text in fl.LOG_CATEGORIES:
        when = "on from instantiation with loggingOn" if cat in on else "on only when SetDebugLogging enables it"
        out.append(f"    <Category name={a(cat)} description={a(f'{text} ({when})')}/>")
    _, task = fl.default_task(resolved)
    out += ["  </LogCategories>",
            f"  <DefaultExperiment startTime=\"0.0\" stopTime={a(c_double(task['duration']))} "
            f"stepSize={a(c_double(resolved['model']['period_s']))}/>"]
    return out


# --------------------------------------------------------------------------------------------
# FMI 2.0


def _fmi2(resolved: dict[str, Any]) -> str:
    variables = fl.fmu_variables(resolved, 2)
    a = quoteattr
    out = _header(resolved, 2)
    out += ["  <CoSimulation",
            f"    modelIdentifier={a(fl.model_identifier(resolved))}",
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
    out += [f"      <File name={a(f)}/>" for f in source_files(resolved, 2)]
    out += ["    </SourceFiles>", "  </CoSimulation>"]
    out += _units(variables, "  ")
    out.append("  <TypeDefinitions>")
    for t in fl.fmu_types(resolved):
        out += [f"    <SimpleType name={a(t.name)} description={a(t.description)}>", "      <Enumeration>"]
        out += [f"        <Item name={a(i.name)} value=\"{i.value}\" description={a(i.description)}/>"
                for i in t.items]
        out += ["      </Enumeration>", "    </SimpleType>"]
    out.append("  </TypeDefinitions>")
    out += _categories_and_experiment(resolved, 2)
    out.append("  <ModelVariables>")
    for v in variables:
        attrs = [f"name={a(v.name)}", f"valueReference=\"{v.vr}\"", f"description={a(v.description)}",
                 f"causality=\"{v.causality}\"", f"variability=\"{v.variability}\""]
        inner = [f"declaredType={a(v.declared_type)}"] if v.declared_type else []
        if v.unit:
            inner.append(f"unit={a(v.unit)}")
        if v.min is not None:
            inner.append(f"min=\"{_number(v.min, v.type)}\"")
        if v.max is not None:
            inner.append(f"max=\"{_number(v.max, v.type)}\"")
        if v.start:
            inner.append(f"start={a(_number(v.start[0], v.type))}")
        out.append(f"    <!-- {v.vr + 1} -->")
        out.append(f"    <ScalarVariable {' '.join(attrs)}>")
        out.append(f"      <{v.type}{' ' + ' '.join(inner) if inner else ''}/>")
        out.append("    </ScalarVariable>")
    # Outputs change only at sample instants, from what the step saw there: between doSteps they
    # depend on no input directly, hence the empty lists (FMI 2.0 2.2.8: no attribute would mean
    # "depends on all knowns"). At initialization they are the resting zeros.
    index = [v.vr + 1 for v in fl.outputs(variables)]
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f"      <Unknown index=\"{i}\" dependencies=\"\"/>" for i in index]
    out += ["    </Outputs>", "    <InitialUnknowns>"]
    out += [f"      <Unknown index=\"{i}\" dependencies=\"\"/>" for i in index]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


# --------------------------------------------------------------------------------------------
# FMI 3.0

def _fmi3(resolved: dict[str, Any]) -> str:
    variables = fl.fmu_variables(resolved, 3)
    a = quoteattr
    out = _header(resolved, 3)
    out += ["  <CoSimulation",
            f"    modelIdentifier={a(fl.model_identifier(resolved))}",
            '    needsExecutionTool="false"',
            '    canBeInstantiatedOnlyOncePerProcess="false"',
            '    canGetAndSetFMUState="true"',
            '    canSerializeFMUState="true"',
            '    providesDirectionalDerivatives="false"',
            '    providesAdjointDerivatives="false"',
            '    providesPerElementDependencies="false"',
            '    canHandleVariableCommunicationStepSize="true"',
            f"    fixedInternalStepSize={a(c_double(resolved['model']['period_s']))}",
            '    maxOutputDerivativeOrder="0"',
            '    providesIntermediateUpdate="false"',
            # with on_fault = end and earlyReturnAllowed, doStep returns at the fault's instant
            '    mightReturnEarlyFromDoStep="true"',
            '    canReturnEarlyAfterIntermediateUpdate="false"',
            '    hasEventMode="false"',
            '    providesEvaluateDiscreteStates="false"/>']
    out += _units(variables, "  ")
    out.append("  <TypeDefinitions>")
    for t in fl.fmu_types(resolved):
        out.append(f"    <EnumerationType name={a(t.name)} description={a(t.description)}>")
        out += [f"      <Item name={a(i.name)} value=\"{i.value}\" description={a(i.description)}/>"
                for i in t.items]
        out.append("    </EnumerationType>")
    out.append("  </TypeDefinitions>")
    out += _categories_and_experiment(resolved, 3)
    out.append("  <ModelVariables>")
    for v in variables:
        attrs = [f"name={a(v.name)}", f"valueReference=\"{v.vr}\"", f"description={a(v.description)}",
                 f"causality=\"{v.causality}\"", f"variability=\"{v.variability}\""]
        if v.declared_type:
            attrs.append(f"declaredType={a(v.declared_type)}")
        if v.unit:
            attrs.append(f"unit={a(v.unit)}")
        if v.min is not None:
            attrs.append(f"min=\"{_number(v.min, v.type)}\"")
        if v.max is not None:
            attrs.append(f"max=\"{_number(v.max, v.type)}\"")
        if v.start:
            attrs.append(f"start={a(' '.join(_number(x, v.type) for x in v.start))}")
        element = fl.FMI3_TYPE_NAMES[v.type]
        if v.count > 1:
            out.append(f"    <{element} {' '.join(attrs)}>")
            out.append(f"      <Dimension start=\"{v.count}\"/>")
            out.append(f"    </{element}>")
        else:
            out.append(f"    <{element} {' '.join(attrs)}/>")
    # as for FMI 2.0: no output depends directly on an input (FMI 3.0 2.4.8)
    out += ["  </ModelVariables>", "  <ModelStructure>"]
    out += [f"    <Output valueReference=\"{v.vr}\" dependencies=\"\"/>" for v in fl.outputs(variables)]
    out += [f"    <InitialUnknown valueReference=\"{v.vr}\" dependencies=\"\"/>" for v in fl.outputs(variables)]
    out += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


def render_model_description(resolved: dict[str, Any], fmi: int = 2) -> str:
    """The text of modelDescription.xml (FMI `fmi`.0 Co-Simulation) for a resolved model."""
    fl.check_fmi(fmi)
    return _fmi2(resolved) if fmi == 2 else _fmi3(resolved)


def render_build_description(resolved: dict[str, Any]) -> str:
    """sources/buildDescription.xml of the FMI 3.0 FMU (FMI 3.0 2.4.10, 2.5.1.3): what to compile, so that
    an importer (fmpy compile) rebuilds the binary from sources/."""
    a = quoteattr
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f"<!-- {resolved['_generated']} -->",
           '<fmiBuildDescription fmiVersion="3.0">',
           f"  <BuildConfiguration modelIdentifier={a(fl.model_identifier(resolved))}>",
           '    <SourceFileSet language="C99">']
    out += [f"      <SourceFile name={a(f)}/>" for f in source_files(resolved, 3)]
    out += ["    </SourceFileSet>", "  </BuildConfiguration>", "</fmiBuildDescription>", ""]
    return "\n".join(out)
