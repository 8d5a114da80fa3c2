"""The plant FMU's documentation/index.html: what it is, how a master drives it, every variable
(rendered from codegen/plant_fmu_layout.py, so it cannot disagree with the XML)."""

from __future__ import annotations

from html import escape

from pcvcc.codegen import plant_fmu_layout as pl
from pcvcc.codegen.contract import Resolved

DOCUMENTATION = "documentation/index.html"


def render_documentation(resolved: Resolved, fmi: int = 2) -> str:
    model = resolved.model
    h = model.period_s
    rows = []
    for v in pl.plant_variables(resolved, fmi):
        lo, hi, words = pl.ranges(v)
        settable = v.causality in ("parameter", "input")
        rows.append(f"<tr><td><code>{escape(v.name)}</code></td><td>{v.vr}</td><td>{v.type}"
                    f"{f' [{v.count}]' if v.count > 1 else ''}</td><td>{v.causality}</td><td>{escape(v.unit)}</td>"
                    f"<td>{escape(words) if settable else ''}</td><td>{escape(v.description)}</td></tr>")
    return "\n".join([
        "<!DOCTYPE html>", f"<!-- {escape(resolved.generated)} -->",
        f"<html><head><meta charset=\"utf-8\"><title>{pl.model_identifier(resolved)}</title></head><body>",
        f"<h1>{pl.model_identifier(resolved)}: the simulated plant of model {escape(model.name)} "
        f"(FMI {fmi}.0 Co-Simulation)</h1>",
        "<p>The differential-drive platform with its two arms as pcvcc's C harness simulates it: servos with "
        "lag, velocity and acceleration limits, wheel slip, encoders, Gaussian noise, a localiser or wheel "
        "odometry, readings delayed by a fixed or random age, dropouts and period jitter. The servos' commands "
        "<code>omega</code> go in; the true configuration <code>q</code>, the servos' velocities <code>v</code>, "
        "the hand points <code>r</code> and the reading <code>q_meas</code> with its number <code>seq</code> and "
        "<code>age</code> come out. Connect <code>q_meas</code>, <code>seq</code> and <code>age</code> to the "
        "controller FMU's <code>q</code>, <code>seq</code>, <code>age</code>, and its <code>omega</code> to this "
        "<code>omega</code>.</p>",
        f"<p><b>Timing.</b> The plant is sampled at h = {h:g} s. A doStep from t_c to t_c + H advances one period, "
        "the command held, at every actuation instant t = (k + 1/2) h in [t_c, t_c + H), then takes the next "
        "reading. A Jacobi master (libcosim, fmpy's SSP simulation) at a step of h/2 so runs the harness's loop: "
        "the controller steps at t_k on the reading of t_k, and its command drives [t_k, t_k+1]. At a step of h "
        "the command drives the period after (one period of loop delay more). The default experiment's step is "
        "h/2.</p>",
        "<p><b>Parameters</b> are fixed: set them before leaving initialization mode. A value outside its range "
        "(NaN included) is refused with Error and a message, the previous value kept; leaving initialization "
        "mode refuses parameters that do not go together (age_min above age_max, dropout_max not below "
        "dropout_every). During initialization mode the outputs are the first reading the parameters make.</p>",
        "<table border=\"1\"><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>unit</th>"
        "<th>allowed</th><th>description</th></tr>", *rows, "</table>", "</body></html>", ""])
