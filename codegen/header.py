"""The generated headers, rendered from the typed contract (codegen/contract.py) through their
templates (codegen/templates/interface.in.h, simulation.in.h, entry.in.h).

Two headers, split along what a program needs:

* ``<name>_interface.h`` (through the fixed name ``pcvcc_model.h``): the controller's interface for
  firmware: dimensions, period, the parameter layout with names and ranges, the step's ports as
  structs and their wiring, the memory, fault bits and words, work sizes, the step functions by
  solver. It names no task, path, plant or log: a firmware project includes it, compiles
  <name>_controller.c and the hand-written runtime, and has the controller.
* ``<name>_simulation.h`` (through ``pcvcc_sim.h``): what the simulated world around it needs: the
  plant, sensor, measurement, log-row and path functions' ports, the task table, the plant table
  and the log layout. Only the harness, the FMU core and the emulator's closed-loop program
  include it.

Names are written once, model-independent (PCVCC_NQ, pcvcc_step_in): a program is compiled against
one model. Everything comes from the resolved data, so the header and the JSON cannot disagree.
"""

from __future__ import annotations

from pcvcc.codegen import templating
from pcvcc.codegen.contract import Resolved
from pcvcc.codegen.fmu_layout import default_task

MODEL_HEADER = "pcvcc_model.h"   # the firmware interface, under the one fixed name the runtime includes
SIM_HEADER = "pcvcc_sim.h"       # the simulation header, under its fixed name


def render_interface_header(resolved: Resolved, first_line: str) -> str:
    """The text of <name>_interface.h (module docstring)."""
    _, task = default_task(resolved)
    return templating.render("interface.in.h", resolved=resolved, first_line=first_line, task=task)


def render_simulation_header(resolved: Resolved, first_line: str) -> str:
    """The text of <name>_simulation.h (module docstring)."""
    return templating.render("simulation.in.h", resolved=resolved, first_line=first_line, model_header=MODEL_HEADER)


def render_entry_header(resolved: Resolved, first_line: str, which: str) -> str:
    """The text of pcvcc_model.h (`which` = "model": the firmware interface) or pcvcc_sim.h
    ("sim": the simulation header): the folder's model under one fixed name (entry.in.h)."""
    name = resolved.model.name
    fixed, target, guard, what = ((MODEL_HEADER, f"{name}_interface.h", "PCVCC_MODEL_H", "the controller's interface")
                                  if which == "model" else
                                  (SIM_HEADER, f"{name}_simulation.h", "PCVCC_SIM_H", "the simulated world"))
    return templating.render("entry.in.h", resolved=resolved, first_line=first_line, fixed=fixed, target=target,
                             guard=guard, what=what)
