"""The FMU wrapper's pcvcc_fmu_config.h, rendered from the variable layout (codegen/fmu_layout.py).

It is data only: the variable table as an X-macro list (one row per value reference, so the
hand-written core firmware_sim/fmu/pcvcc_fmu.c expands it into its own table and no type crosses the
generated boundary), the GUID, the log categories and the enumeration values the core needs. It
includes the model's simulation header (pcvcc_sim.h), whose task table holds the start values the XML's
come from.
"""

from __future__ import annotations

from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen import templating
from pcvcc.codegen.contract import Resolved

CONFIG_HEADER = "pcvcc_fmu_config.h"
CONFIG_TEMPLATE = "fmu_config.in.h"


def _range(v: fl.Variable, types: dict[str, fl.EnumType]) -> tuple[int, int, int, str]:
    """(has_range, min, max, allowed in words) of a settable Integer or Enumeration."""
    if v.type == "Real" or v.access in ("OUTPUT", "LOCAL", "INDEPENDENT") or v.min is None:
        return 0, 0, 0, ""
    if v.type == "Enumeration":
        return 1, v.min, v.max, types[v.declared_type].allowed()
    if v.max is None:
        return 1, v.min, 2 ** 31 - 1, f">= {v.min}"
    return 1, v.min, v.max, f"{v.min}..{v.max}"


def render_fmu_header(resolved: Resolved, fmi: int = 2) -> str:
    """The text of pcvcc_fmu_config.h for FMI version `fmi` (templates/fmu_config.in.h)."""
    variables = fl.fmu_variables(resolved, fmi)
    types = {t.name: t for t in fl.fmu_types(resolved)}
    index, task = fl.default_task(resolved)
    groups: dict[str, list[fl.Variable]] = {}
    for v in variables:
        groups.setdefault(v.target, []).append(v)

    def item(type_name: str, item_name: str) -> int:
        return next(i.value for i in types[type_name].items if i.name == item_name)

    on = fl.logging_on_categories(fmi)
    return templating.render(
        CONFIG_TEMPLATE, resolved=resolved, fmi=fmi, fl=fl, identifier=fl.model_identifier(resolved),
        guid=fl.fmu_guid(resolved, fmi), task_index=index, task=task, item=item, groups=groups,
        logging_on=[key for key, cat, _ in fl.LOG_CATEGORIES if cat in on],
        variables=[(v, _range(v, types)) for v in variables])
