"""The controller step's ports: the one table its inputs and outputs are written in.

Everything that crosses Python and C about the step is rendered from this table: the CasADi
Function's input and output names and order (pcvcc.controller.step), the firmware header's
`pcvcc_step_in` / `pcvcc_step_out` structs and their wiring (codegen/header.py), the FMU's
variables and the backends' calls by name (`step_call`). A port named X with an output X_next is
memory: the runtime carries it from one period to the next (`pcvcc_memory`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Port:
    """One input or output of the step.

    Attributes:
        name: the CasADi name, the C struct member and the FMU variable's stem.
        size: "1", "nq" (5 + 2m), "n" (2 + 2m), "6", "np" (the parameters) or "mem" (the memory).
        unit: for the documentation and the FMU ("" where the entries differ).
        description: what it is.
        default: an input's value for a caller that has nothing to say (None: the caller must give it).
    """

    name: str
    size: str
    unit: str
    description: str
    default: float | None = None


STEP_IN: tuple[Port, ...] = (
    Port("t", "1", "s", "time of this period (the step predicts over the time since the last call)"),
    Port("q", "nq", "", "measured configuration (x_sp, y_sp [m], mu, phi_l, phi_r, theta_l, theta_r [rad])"),
    Port("age", "1", "1", "the reading's age [periods] when the step gets it; < 0: unknown, the configured "
                          "delay (ctl_delay)", -1.0),
    Port("seq", "1", "1", "the reading's sequence counter: it changes with every fresh reading"),
    Port("r_p", "6", "m", "desired end-effector points, left then right hand"),
    Port("dr_p", "6", "m/s", "their rates"),
    Port("ddr_p", "6", "m/s2", "their second derivatives: the step aims at the path's point at the end of the "
                               "period (0: at the first-order extrapolation)", 0.0),
    Port("p", "np", "", "parameter vector (pcvcc/controller/params.py), checked when set"),
    Port("hold", "1", "1", "the periods this command will be held (1 but for a long FMU communication step)", 1.0),
    Port("s", "6", "", "auxiliary state s of the DNN (Eq. 26): memory"),
    Port("mem", "mem", "", "the estimator's, command shaping's and monitors' memory "
                           "(pcvcc/controller/memory.py), zeros at the start"),
)
STEP_OUT: tuple[Port, ...] = (
    Port("omega", "n", "rad/s", "the servos' velocity commands, wheels then joints"),
    Port("s_next", "6", "", "s for the next period"),
    Port("mem_next", "mem", "", "the memory for the next period"),
    Port("fault", "1", "1", "fault bits (pcvcc/controller/faults.py), 0 when healthy"),
    Port("track_err", "1", "m", "|r_p - r| of the estimate"),
    Port("active", "n", "1", "+1 where omega sits on its upper bound, -1 on its lower, 0 inside"),
    Port("r", "6", "m", "both hands' points of the estimate"),
    Port("s_l", "3", "m", "the left mount point of the estimate"),
)
STEP_INPUTS = [p.name for p in STEP_IN]
STEP_OUTPUTS = [p.name for p in STEP_OUT]
MEMORY_PORTS = [p.name for p in STEP_IN if f"{p.name}_next" in STEP_OUTPUTS]


def port_sizes(m: int, n_params: int, n_memory: int) -> dict[str, int]:
    """The size of each size key for arms of m joints."""
    return {"1": 1, "3": 3, "6": 6, "nq": 5 + 2 * m, "n": 2 + 2 * m, "np": n_params, "mem": n_memory}


def step_call(step, **inputs: Any) -> dict[str, np.ndarray]:
    """Call the step (a CasADi Function of STEP_IN) by name; inputs with a default may be left
    out. Returns every output by name as a flat numpy array."""
    args = {}
    for port in STEP_IN:
        if port.name in inputs:
            args[port.name] = inputs.pop(port.name)
        elif port.default is not None:
            args[port.name] = port.default
        else:
            raise TypeError(f"the step's input {port.name!r} is missing")
    if inputs:
        raise TypeError(f"the step has no input {sorted(inputs)[0]!r} (inputs: {', '.join(STEP_INPUTS)})")
    out = step.call(args)
    return {k: np.asarray(v).ravel() for k, v in out.items()}
