"""The law stage against its equations written out in numpy (module docstring of
pcvcc.controller.law): the operation-saving forms the stage is built in (fill-reducing order,
systems divided through by their gain, shared reciprocals) compute the same numbers up to rounding,
for the paper's gains and for zeta = 0 (no position feedback)."""

from __future__ import annotations

import numpy as np
import pytest

from pcvcc.config.starts import solved_task
from pcvcc.controller import criterion
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.controller.step import stage_functions
from pcvcc.tasks.robots import initial_configuration

SAMPLES = 60


def _reference(solver, t, q, s, r_p, dr_p, ddr_p, P, robot, h, H):
    """omega, omega_ff and s+ by the equations: backward Euler of Eq. 26, Eq. 27 / 37, Eq. 21
    (omega_ff: K's+ and, tracking, the null-space motion kappa; docs/actuators.md)."""
    r, K, s_l, C2 = (np.asarray(v) for v in robot.kinematics(q))
    r, s_l = r.ravel(), s_l.ravel()
    A, eye = K @ K.T, np.eye(6)
    cycle = max(P["cycle_s"], h)
    tc = t - cycle * np.floor(t / cycle) if P["cycle_s"] > 0 else t
    I = np.asarray(criterion.criterion_vector(tc, q, s_l, P, robot.m, H)).ravel()
    L = np.asarray(criterion.least_squares_L(C2, P["b"], I)).ravel()
    hs = H * P["sigma"]
    if solver == "tracking":
        s_new = np.linalg.solve(eye + hs * A, s + hs * dr_p)
        e_end = r_p - r + (s_new - s) / P["sigma"] + H * H / 2 * ddr_p
        fb = P["zeta"] * np.linalg.solve(eye + H * P["zeta"] * A, e_end)
        kappa = P["alpha"] * (L - K.T @ np.linalg.solve(A, K @ L))
        u = K.T @ (fb + s_new) + kappa
        ff = K.T @ s_new + kappa   # the feed-forward: the path's rate and the null-space motion
    else:
        s_new = np.linalg.solve(eye + hs * A, s)
        u = K.T @ s_new + P["alpha"] * L
        ff = K.T @ s_new
    theta = q[5:5 + 2 * robot.m]
    lo, hi = P["omega_min"].copy(), P["omega_max"].copy()
    lo[2:] = np.clip((P["theta_min"] - theta) / H, P["omega_min"][2:], P["omega_max"][2:])
    hi[2:] = np.clip((P["theta_max"] - theta) / H, P["omega_min"][2:], P["omega_max"][2:])
    return np.clip(u, lo, hi), ff, s_new, lo, hi


@pytest.mark.parametrize("solver, task_name, zeta, cycle_s", [
    ("tracking", "ok-straight", None, None), ("tracking", "ok-straight", 0.0, None),
    ("tracking", "ok-straight", None, 2.5),   # a task that repeats: g(t) restarts every cycle
    ("adjust", "adjust", None, None)])
def test_the_law_stage_computes_its_equations(config, robot, solver, task_name, zeta, cycle_s):
    layout = ParamLayout.for_arms(config.m)
    task = solved_task(config, config.task(task_name))
    p = task_parameters(config, task)
    for name, value in (("zeta", zeta), ("cycle_s", cycle_s)):
        if value is not None:
            p[layout.field(name).offset] = value
    P = {f.name: (p[f.offset:f.offset + f.size] if f.size > 1 else float(p[f.offset])) for f in layout.fields}
    _, law, _ = stage_functions(robot, layout, config.period, solver, "t", max_delay=config.max_delay_periods)
    q0 = np.asarray(initial_configuration(config, task.initial)).ravel()
    r0 = np.asarray(robot.r(q0)).ravel()
    rng = np.random.default_rng(5)
    for _ in range(SAMPLES):
        q = q0 + rng.normal(0, 0.2, q0.size)
        t, periods = rng.uniform(0, 12), float(rng.integers(1, 3))
        s, r_p, dr_p, ddr_p = rng.normal(0, .1, 6), r0 + rng.normal(0, .01, 6), rng.normal(0, .1, 6), rng.normal(0, .1, 6)
        out = dict(zip(law.name_out(), (np.asarray(v).ravel() for v in law(t, q, s, r_p, dr_p, ddr_p, p, periods))))
        ref = _reference(solver, t, q, s, r_p, dr_p, ddr_p, P, robot, config.period, periods * config.period)
        for name, want in zip(("omega", "omega_ff", "s_new", "lo", "hi"), ref):
            scale = max(1.0, np.max(np.abs(want)))
            np.testing.assert_allclose(out[name], want, rtol=0, atol=1e-9 * scale, err_msg=name)
