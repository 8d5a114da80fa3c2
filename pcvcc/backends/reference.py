"""A continuous-time reference run of the DNN (Eq. 27 or 37) in closed loop with the robot.

The loop is stiff (zeta eig(KK') reaches ~1e5 1/s), so it is integrated implicitly with
CasADi's CVODES (BDF) at tight tolerances. The sampled controller is checked against it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pcvcc.backends.setup import TaskSetup
from pcvcc.controller.dnn import dnn_rhs
from pcvcc.controller.params import ParamLayout
from pcvcc.tasks.robots import robot_for


def continuous_reference(setup: TaskSetup, times: np.ndarray, *, rtol: float = 1e-10,
                         atol: float = 1e-12) -> dict[str, np.ndarray]:
    """Integrate q' = N(q) omega, s' = ds of the continuous DNN and sample it at `times`.

    Returns:
        dict with "t" (k), "q" (k x nq), "s" (k x 6), "r" (k x 6) and "r_p" (k x 6).
    """
    model = robot_for(setup.config)
    layout = ParamLayout.for_arms(setup.config.m)
    rhs = dnn_rhs(model, layout, setup.task.solver)
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", model.nq)
    s = ca.SX.sym("s", 6)
    r_p, dr_p = setup.path(t)[:2]
    omega, ds = rhs(t, q, s, r_p, dr_p, ca.DM(setup.params))
    ode = ca.vertcat(model.N(q) @ omega, ds)
    x = ca.vertcat(q, s)
    times = np.asarray(times, dtype=float)
    sim = ca.integrator("reference", "cvodes", {"x": x, "t": t, "ode": ode}, float(times[0]),
                        times[1:].tolist(), {"abstol": atol, "reltol": rtol, "max_num_steps": 200000})
    x0 = np.concatenate([setup.q0, np.zeros(6)])
    xs = np.asarray(sim(x0=x0)["xf"]).T
    xs = np.vstack([x0, xs])
    qs = xs[:, :model.nq]
    rs = np.array([np.asarray(model.r(qk)).ravel() for qk in qs])
    rps = np.array([np.asarray(setup.path(tk)[0]).ravel() for tk in times])
    return {"t": times, "q": qs, "s": xs[:, model.nq:], "r": rs, "r_p": rps}
