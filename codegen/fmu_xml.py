"""The FMU's modelDescription.xml (FMI 2.0 or FMI 3.0 Co-Simulation) and, for FMI 3.0, its
sources/buildDescription.xml, rendered from the variable layout (codegen/fmu_layout.py) alone
through their templates (codegen/templates/modelDescription2.in.xml, modelDescription3.in.xml,
buildDescription.in.xml).

Same inputs, same bytes: no date, attributes in a fixed order. The capability flags say what the
wrapper does (firmware_sim/fmu/pcvcc_fmu.h): any communication step size (the controller steps at
its own sample instants inside a doStep), no input interpolation, no output derivatives, FMU
state get/set and serialisation, several instances per process.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from pcvcc import __version__
from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen import templating
from pcvcc.codegen.contract import Resolved
from pcvcc.codegen.fmu_header import CONFIG_HEADER
from pcvcc.codegen.header import MODEL_HEADER, SIM_HEADER
from pcvcc.codegen.templating import c_double

WRAPPERS = {2: "fmu2.c", 3: "fmu3.c"}
# firmware_sim/'s runtime (the harness's too), its simulation side (the tasks' paths) and the FMU core
# and the FMU runtime every model shares (fmu_common.c, fmu_types.h, fmu_api.h; fmu_core.h names the model)
CORE_SOURCES = ("pcvcc_runtime.c", "pcvcc_tasks.c", "pcvcc_fmu.c", "fmu_common.c")
CORE_HEADERS = ("pcvcc_runtime.h", "pcvcc_tasks.h", "pcvcc_fmu.h", "fmu_core.h", "fmu_types.h", "fmu_api.h")
# the firmware_sim/ folder (product) each of them comes from; sources/ holds them side by side
PRODUCT_OF = {"pcvcc_runtime": "runtime", "pcvcc_tasks": "world", "pcvcc_fmu": "fmu", "fmu2": "fmu", "fmu3": "fmu",
              "fmu_common": "fmu", "fmu_core": "fmu", "fmu_types": "fmu", "fmu_api": "fmu"}
BUILD_DESCRIPTION = "buildDescription.xml"


def source_files(resolved: Resolved, fmi: int = 2) -> list[str]:
    """The C files compiled into the FMU's binary: the generated controller and paths (the plant is
    the master's business), the runtime and its simulation side, the FMU core and the version's
    wrapper."""
    name = resolved.model.name
    return [f"{name}_controller.c", f"{name}_paths.c", *CORE_SOURCES, WRAPPERS[fmi]]


def header_files(resolved: Resolved) -> list[str]:
    """The headers that sources/ also holds: the model's generated ones, the runtime's and the
    core's, and the rendered pcvcc_fmu_config.h."""
    name = resolved.model.name
    return sorted([f"{name}_controller.h", *resolved.simulation_headers, f"{name}_interface.h",
                   f"{name}_simulation.h", MODEL_HEADER, SIM_HEADER, *CORE_HEADERS, CONFIG_HEADER])


def hand_written_files(fmi: int = 2) -> tuple[str, ...]:
    """The files of sources/ that come from firmware_sim/ as they are."""
    return (WRAPPERS[fmi], *CORE_SOURCES, *CORE_HEADERS)


def hand_written_path(fname: str) -> str:
    """Where a file of hand_written_files() lives under firmware_sim/: <product>/<fname>."""
    return f"{PRODUCT_OF[fname.rsplit('.', 1)[0]]}/{fname}"


def _number(x: float | int, kind: str) -> str:
    return str(int(x)) if kind != "Real" else c_double(x)


def _bounds_and_start(v: fl.Variable, starts: str) -> list[str]:
    a = quoteattr
    out = [f"declaredType={a(v.declared_type)}"] if v.declared_type else []
    if v.unit:
        out.append(f"unit={a(v.unit)}")
    if v.min is not None:
        out.append(f"min=\"{_number(v.min, v.type)}\"")
    if v.max is not None:
        out.append(f"max=\"{_number(v.max, v.type)}\"")
    if v.start:
        out.append(f"start={a(starts)}")
    return out


def _scalar_attributes(v: fl.Variable) -> str:
    """The attributes of an FMI 2.0 <Real>, <Integer> or <Enumeration> element, with their space."""
    inner = _bounds_and_start(v, _number(v.start[0], v.type) if v.start else "")
    return " " + " ".join(inner) if inner else ""


def _array_attributes(v: fl.Variable) -> str:
    """The attributes of an FMI 3.0 variable element."""
    a = quoteattr
    attrs = [f"name={a(v.name)}", f"valueReference=\"{v.vr}\"", f"description={a(v.description)}",
             f"causality=\"{v.causality}\"", f"variability=\"{v.variability}\""]
    return " ".join(attrs + _bounds_and_start(v, " ".join(_number(x, v.type) for x in v.start)))


def _base_units(unit: str) -> str:
    """The exponents of <BaseUnit> for `unit`, with their leading space ("" for a dimensionless one)."""
    exps = " ".join(f"{k}={quoteattr(str(e))}" for k, e in sorted(fl.SI_UNITS[unit].items()))
    return " " + exps if exps else ""


def render_model_description(resolved: Resolved, fmi: int = 2) -> str:
    """The text of modelDescription.xml (FMI `fmi`.0 Co-Simulation) for a resolved model
    (templates/modelDescription2.in.xml, modelDescription3.in.xml)."""
    fl.check_fmi(fmi)
    variables = fl.fmu_variables(resolved, fmi)
    _, task = fl.default_task(resolved)
    outputs = fl.outputs(variables)
    return templating.render(
        f"modelDescription{fmi}.in.xml", resolved=resolved, version=__version__,
        identifier=fl.model_identifier(resolved), guid=fl.fmu_guid(resolved, fmi), task=task,
        sources=source_files(resolved, fmi), variables=variables, types=fl.fmu_types(resolved),
        categories=fl.LOG_CATEGORIES, logging_on=set(fl.logging_on_categories(fmi)), base_units=_base_units,
        scalar_attributes=_scalar_attributes, array_attributes=_array_attributes, fmi3_types=fl.FMI3_TYPE_NAMES,
        # FMI 2.0 names a variable by its 1-based index, FMI 3.0 by its value reference
        outputs=[v.vr + 1 for v in outputs] if fmi == 2 else outputs)


def render_build_description(resolved: Resolved) -> str:
    """sources/buildDescription.xml of the FMI 3.0 FMU (templates/buildDescription.in.xml)."""
    return templating.render("buildDescription.in.xml", resolved=resolved, identifier=fl.model_identifier(resolved),
                             sources=source_files(resolved, 3))
