"""The FMU's documentation/index.html (FMI 2.0 2.3, FMI 3.0 2.5.1.1: the documentation's entry
point): how to drive the FMU and every variable with its unit, start value and description,
rendered from the variable layout (codegen/fmu_layout.py) like modelDescription.xml. No date."""

from __future__ import annotations

from html import escape
from typing import Any

from pcvcc.codegen import fmu_layout as fl

DOCUMENTATION = "documentation/index.html"


def _start(v: fl.Variable) -> str:
    if not v.start:
        return ""
    text = " ".join(f"{x:.17g}" if v.type == "Real" else str(int(x)) for x in v.start)
    return text if len(text) <= 80 else text[:77] + "..."


def render_documentation(resolved: dict[str, Any], fmi: int = 2) -> str:
    """The text of documentation/index.html of the FMI `fmi`.0 FMU."""
    variables = fl.fmu_variables(resolved, fmi)
    model = resolved["model"]
    h = model["period_s"]
    _, task = fl.default_task(resolved)
    ident = fl.model_identifier(resolved)
    e = escape
    rows = []
    for v in variables:
        kind = fl.FMI3_TYPE_NAMES[v.type] if fmi == 3 else v.type
        size = f"[{v.count}]" if v.count > 1 else ""
        rows.append(f"<tr><td><code>{e(v.name)}{size}</code></td><td>{e(v.causality)}</td><td>{e(v.variability)}</td>"
                    f"<td>{e(kind)}{' ' + e(v.declared_type) if v.declared_type else ''}</td><td>{e(v.unit)}</td>"
                    f"<td>{e(_start(v))}</td><td>{v.vr}</td><td>{e(v.description)}</td></tr>")
    types = []
    for t in fl.fmu_types(resolved):
        items = "".join(f"<li><code>{i.value}</code> <code>{e(i.name)}</code>: {e(i.description)}</li>"
                        for i in t.items)
        types.append(f"<h3><code>{e(t.name)}</code>: {e(t.description)}</h3><ul>{items}</ul>")
    cats = "".join(f"<li><code>{e(c)}</code>: {e(text)}</li>" for _, c, text in fl.LOG_CATEGORIES)
    setdebug = ("loggingOn true leaves exactly those on (FMI 2.0 2.1.5: only the listed categories are output) and "
                "false switches those off" if fmi == 2 else
                "loggingOn true switches those on and false those off, the others as they were (FMI 3.0 2.3.1)")
    status = ("doStep returns <code>fmi2Discard</code>, <code>fmi2GetBooleanStatus(fmi2Terminated)</code> is true "
              "and <code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> is the fault's instant"
              if fmi == 2 else
              "doStep returns <code>terminateSimulation</code> (and returns early at the fault's instant when "
              "the importer allows early return)")
    return f"""<!DOCTYPE html>
<!-- {e(resolved['_generated'])} -->
<html lang="en">
<head>
<meta charset="utf-8">
<title>{e(ident)}: the PCVCC controller as an FMI {fmi}.0 Co-Simulation FMU</title>
<style>body {{ font-family: sans-serif; max-width: 70em; margin: 2em auto; }} td, th {{ border-bottom: 1px solid #ccc;
padding: 0.2em 0.5em; vertical-align: top; text-align: left; }} table {{ border-collapse: collapse; }}</style>
</head>
<body>
<h1>{e(ident)}: the PCVCC controller of model <code>{e(model['name'])}</code> (FMI {fmi}.0 Co-Simulation)</h1>
<p>The velocity controller of a double-arm mobile robot (PCVCC scheme, dynamic-neural-network solver), generated
by pcvcc as C and wrapped as an FMU. It reads the robot's measured configuration <code>q</code> and the desired
points of both hands and commands the wheel and joint velocities <code>omega</code>. The plant is the master's:
connect its configuration to <code>q</code> and <code>omega</code> to its velocity inputs.</p>

<h2>How to drive it</h2>
<ul>
<li><b>A sampled controller.</b> It steps at its own sample instants t = k h, h = {h:g} s, whatever the
communication step: a doStep from t<sub>c</sub> over H runs the controller at every instant in
[t<sub>c</sub>, t<sub>c</sub> + H) with the inputs as set at t<sub>c</sub>, and the outputs are the last
instant's, held until the next. Any step size and start time work; for tracking, a step of h or less
(a longer step shows the plant only the last instant's command). The default experiment runs 0 to
{float(task['duration']):g} s at h.</li>
<li><b>A master that holds each output over a longer step.</b> With <code>output_hold = step</code> the
controller steps once per doStep, at its first instant, and designs that command for the whole step, which
must then be a whole number of periods h from a sample instant (another step is an error): a zero-order-hold
master at 10 ms then keeps the 1 kHz law tracking. The default, <code>instant</code>, is the sampled controller
above.</li>
<li><b>The path.</b> By default (<code>task = inputs</code>) the desired points come from the inputs
<code>r_p</code> and <code>dr_p</code>; their start values hold both hands where the start pose puts them, so with
nothing connected the robot stays at rest. Setting <code>task</code> to one of the generated tasks runs its path
from t = 0 instead, and <code>r_p</code>, <code>dr_p</code> are then unused.</li>
<li><b>The sensor check.</b> <code>seq</code> is optional. Left alone, every sample instant takes <code>q</code>
as fresh and the stale-sensor check is off. Its first change arms the check: from then on <code>q</code> counts as
fresh only where <code>seq</code> changed since the previous instant, a held <code>q</code> is predicted over its
age, and <code>stale_periods</code> periods without a fresh one stop the robot (fault 4). Count measurements from
1 (its start value is 0) to arm it from the start.</li>
<li><b>Faults.</b> <code>fault</code> holds the fault bits: {e(fl.fault_text(resolved))}. With
<code>on_fault = continue</code> (the default) the run goes on with omega = 0 while a stopping fault lasts and
the doStep in which it begins returns a warning; with <code>on_fault = end</code> the FMU ends the run at the
fault's sample instant: {status}.</li>
<li><b>Logging.</b> Only enabled categories log. Instantiation with loggingOn false enables none (the FMU
then never calls the logger, errors included), with loggingOn true {', '.join(fl.logging_on_categories(fmi))}.
SetDebugLogging with no categories switches all of them on or off; with categories, {setdebug}.<ul>{cats}</ul></li>
<li><b>State.</b> FMU states can be got, set and serialised (a rollback repeats a run bit for bit); several
instances may live in one process.</li>
</ul>

<h2>Types</h2>
{''.join(types)}

<h2>Variables</h2>
<table>
<tr><th>name</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>value
reference</th><th>description</th></tr>
{chr(10).join(rows)}
</table>
</body>
</html>
"""
