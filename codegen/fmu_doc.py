"""The FMU's documentation/index.html (FMI 2.0 2.3, FMI 3.0 2.5.1.1: the documentation's entry
point): how to drive the FMU and every variable with its unit, start value and description,
rendered from the variable layout (codegen/fmu_layout.py) like modelDescription.xml, through
codegen/templates/index.in.html. No date."""

from __future__ import annotations

from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen import templating
from pcvcc.codegen.contract import Resolved

DOCUMENTATION = "documentation/index.html"
DOCUMENTATION_TEMPLATE = "index.in.html"


def _start(v: fl.Variable) -> str:
    if not v.start:
        return ""
    text = " ".join(f"{x:.17g}" if v.type == "Real" else str(int(x)) for x in v.start)
    return text if len(text) <= 80 else text[:77] + "..."


def render_documentation(resolved: Resolved, fmi: int = 2) -> str:
    """The text of documentation/index.html of the FMI `fmi`.0 FMU (templates/index.in.html)."""
    setdebug = ("loggingOn true leaves exactly those on (FMI 2.0 2.1.5: only the listed categories are output) and "
                "false switches those off" if fmi == 2 else
                "loggingOn true switches those on and false those off, the others as they were (FMI 3.0 2.3.1)")
    status = ("doStep returns <code>fmi2Discard</code>, <code>fmi2GetBooleanStatus(fmi2Terminated)</code> is true "
              "and <code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> is the fault's instant"
              if fmi == 2 else
              "doStep returns <code>terminateSimulation</code> (and returns early at the fault's instant when "
              "the importer allows early return)")
    return templating.render(
        DOCUMENTATION_TEMPLATE, resolved=resolved, fmi=fmi, ident=fl.model_identifier(resolved),
        task=fl.default_task(resolved)[1], variables=fl.fmu_variables(resolved, fmi), types=fl.fmu_types(resolved),
        categories=fl.LOG_CATEGORIES, logging_on=fl.logging_on_categories(fmi), fault_text=fl.fault_text(resolved),
        setdebug=setdebug, status=status, start=_start,
        kind=lambda v: fl.FMI3_TYPE_NAMES[v.type] if fmi == 3 else v.type)
