"""The sampled controller step: stable at 1 kHz with the paper's gains, Eq. 27's equilibrium kept
exactly, and Eq. 27 recovered as the period h goes to zero."""

from __future__ import annotations

import numpy as np
import pytest

from pcvcc.controller.dnn import dnn_rhs
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.controller.ports import STEP_INPUTS, STEP_OUTPUTS, step_call
from pcvcc.controller.step import controller_step
from pcvcc.tasks.robots import initial_configuration
from pcvcc.runs.model_check import random_state
from pcvcc.tasks.plant import Plant


@pytest.fixture(scope="module")
def layout(config):
    return ParamLayout.for_arms(config.m)


def _arr(x):
    return np.asarray(x).ravel()


def _memory(config):
    """The step's memory at the start: zeros."""
    return np.zeros(memory_layout(config.m, config.max_delay_periods).size)


def _healthy(step, t, q, s, r_p, dr_p, p):
    """One call with a fresh measurement (seq 1 after the zero memory), the command held one period:
    the outputs by name."""
    return step_call(step, t=t, q=q, s=s, r_p=r_p, dr_p=dr_p, p=p, seq=1.0,
                     mem=np.zeros(step.size1_in(step.index_in("mem"))))


def _inside_bounds_state(config, robot, rng):
    """A random q and small inputs that keep the unclamped command well inside the bounds."""
    task = config.task("ok-straight")
    q = initial_configuration(config, task.initial)
    q[5:] += rng.uniform(-0.3, 0.3, 2 * config.m)
    q[2] = rng.uniform(-0.2, 0.2)
    q[3:5] = rng.uniform(-1e-4, 1e-4, 2)   # the wheel-mode row has gain alpha lambda2 = 1000 1/s
    r = _arr(robot.r(q))
    return q, r + rng.uniform(-1e-6, 1e-6, 6), rng.uniform(-0.05, 0.05, 6), rng.uniform(-0.05, 0.05, 6)


def test_step_has_named_inputs_and_outputs(config, robot, layout):
    step = controller_step(robot, layout, 1e-3)
    assert step.name_in() == STEP_INPUTS == ["t", "q", "age", "seq", "r_p", "dr_p", "ddr_p", "p", "hold", "s", "mem"]
    assert step.name_out() == STEP_OUTPUTS == ["omega", "s_next", "mem_next", "fault", "track_err", "active", "r", "s_l"]
    assert step.size_in(step.index_in("p")) == (layout.size, 1)
    assert step.size_in(step.index_in("mem")) == step.size_out(step.index_out("mem_next")) == (
        memory_layout(config.m, config.max_delay_periods).size, 1)


def test_equilibrium_of_eq_27_is_kept_exactly(config, robot, layout):
    """r = r_p and KK's = r_p': s_next = s, no feedback, omega = K's + kappa as in Eq. 27."""
    step = controller_step(robot, layout, 1e-3)
    rhs = dnn_rhs(robot, layout, "tracking")
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    rng = np.random.default_rng(20)
    for _ in range(20):
        q = random_state(config, rng)
        K = np.asarray(robot.K(q))
        dr_p = rng.uniform(-0.05, 0.05, 6)
        s = np.linalg.solve(K @ K.T, dr_p)
        r = _arr(robot.r(q))
        out = _healthy(step, 5.0, q, s, r, dr_p, p)
        np.testing.assert_allclose(out["s_next"], s, rtol=1e-12, atol=1e-14 * np.abs(s).max())
        # no fault; the estimate is the reading to a rounding (q_prior + (q - q_prior)), so r of it is r_p to one
        assert float(out["fault"][0]) == 0.0 and float(out["track_err"][0]) < 1e-14
    # with the criterion at rest too, omega is Eq. 27's omega to rounding
    q = initial_configuration(config, task.initial)
    K = np.asarray(robot.K(q))
    dr_p = np.array([0.01, -0.02, 0.005, 0.0, 0.01, -0.01])
    s = np.linalg.solve(K @ K.T, dr_p)
    r = _arr(robot.r(q))
    omega_h = _healthy(step, 0.0, q, s, r, dr_p, p)["omega"]
    omega_c, ds = (_arr(v) for v in rhs(0.0, q, s, r, dr_p, p))
    np.testing.assert_allclose(omega_h, omega_c, rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(ds)) < 1e-12
    np.testing.assert_allclose(K @ omega_h, dr_p, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("solver", ["tracking", "adjust"])
def test_step_tends_to_the_continuous_dnn_as_h_goes_to_zero(config, robot, layout, solver):
    """omega(h) -> omega of Eq. 27/37 and (s_next - s)/h -> s', both with an O(h) error."""
    rhs = dnn_rhs(robot, layout, solver)
    p = task_parameters(config, config.task("ok-straight"))   # gentle gains keep omega inside
    rng = np.random.default_rng(21)
    q, r_p, dr_p, s = _inside_bounds_state(config, robot, rng)
    t = 3.0
    omega_c, ds_c = (_arr(v) for v in rhs(t, q, s, r_p, dr_p, p))
    assert np.all(np.abs(omega_c) < 1.4), "the test state must keep omega off its bounds"
    errs = []
    # the feedback's implicit factor (I + h zeta KK')^-1 is near I only once h zeta eig << 1
    for h in (1e-6, 1e-7, 1e-8, 1e-9):
        out = _healthy(controller_step(robot, layout, h, solver), t, q, s, r_p, dr_p, p)
        e_w = np.max(np.abs(out["omega"] - omega_c)) / np.max(np.abs(omega_c))
        e_s = np.max(np.abs((out["s_next"] - s) / h - ds_c)) / np.max(np.abs(ds_c))
        errs.append(max(e_w, e_s))
    assert errs[-1] < 1e-3
    for a, b in zip(errs, errs[1:]):
        assert b < a / 5, errs   # first order in h


def test_sampled_loop_at_1khz_with_paper_gains_is_stable_from_a_1cm_error(config, robot, layout):
    """The paper's zeta = 1e5, sigma = 1000 give h zeta eig(KK') ~ 10-130 at 1 kHz; the implicit
    step still pulls a 1 cm error down without oscillation and keeps s bounded."""
    h = 1e-3
    step = controller_step(robot, layout, h)
    plant = Plant(config)
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    r_p = plant.measure(q) + np.array([0.01, 0.0, -0.005, 0.0, 0.006, 0.0])  # hold a fixed target
    s = np.zeros(6)
    errs = []
    mem = _memory(config)
    for k in range(400):
        out = step_call(step, t=k * h, q=q, seq=k + 1, r_p=r_p, dr_p=np.zeros(6), p=p, s=s, mem=mem)
        omega, s, mem, fault, err = (out[n] for n in ("omega", "s_next", "mem_next", "fault", "track_err"))
        assert fault[0] == 0
        errs.append(float(err[0]))
        assert np.all(np.abs(omega) <= 1.5 + 1e-12) and np.all(np.isfinite(s))
        q = plant.advance(q, omega, h)
    errs = np.array(errs)
    assert np.all(np.diff(errs) <= 1e-12), "error must shrink every period (no overshoot)"
    assert errs[-1] < 1e-9
    assert np.max(np.abs(s)) < 1e-6   # r_p' = 0: s decays, it does not ring


def test_forward_euler_at_1khz_would_be_unstable_with_paper_gains(config, robot):
    """Why the step is implicit: the explicit update's loop gain exceeds 2 at the start pose."""
    task = config.task("ok-straight")
    K = np.asarray(robot.K(initial_configuration(config, task.initial)))
    eig = np.linalg.eigvalsh(K @ K.T)
    h, g = 1e-3, task.gains
    assert h * g.zeta * eig.max() > 2 and h * g.zeta * eig.min() > 2
    # the implicit feedback's contraction (1 + h zeta eig)^-1 is < 1 for every eigenvalue
    assert np.all(1.0 / (1.0 + h * g.zeta * eig) < 1.0)


def test_min_norm_scheme_is_the_same_step_with_kappa_zero(config, robot, layout):
    """With alpha = 0 and the DNN at rest, omega is the minimum-norm K^+ r_p'."""
    step = controller_step(robot, layout, 1e-3)
    task = config.task("ok-straight")
    p = task_parameters(config, task, scheme="min-norm")
    assert p[layout.field("alpha").offset] == 0.0
    q = random_state(config, np.random.default_rng(22))
    K = np.asarray(robot.K(q))
    dr_p = np.array([0.02, 0.01, -0.01, 0.0, 0.02, 0.01])
    s = np.linalg.solve(K @ K.T, dr_p)
    omega = _healthy(step, 9.0, q, s, _arr(robot.r(q)), dr_p, p)["omega"]
    np.testing.assert_allclose(omega, np.linalg.pinv(K) @ dr_p, rtol=1e-10, atol=1e-14)


def test_active_output_flags_the_clamped_entries(config, robot, layout):
    step = controller_step(robot, layout, 1e-3)
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    r = _arr(robot.r(q))
    out = _healthy(step, 0.0, q, np.zeros(6), r + np.array([0.5, 0, 0, 0, 0, 0]), np.zeros(6), p)
    omega, active = out["omega"], out["active"]
    assert np.any(active != 0)
    bound = np.array(config.omega_max)   # 1.5 rad/s, the Sawyer's j1 1.328 (its URDF limit)
    np.testing.assert_array_equal(np.abs(omega[active != 0]), bound[active != 0])
    assert np.all(np.abs(omega[active == 0]) < bound[active == 0])
    np.testing.assert_array_equal(np.sign(omega[active != 0]), active[active != 0])
