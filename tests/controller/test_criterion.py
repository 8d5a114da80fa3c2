"""The criterion (Eqs. 18-21): L is W's least-squares solution, kappa lies in K's null space."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pcvcc.controller import criterion, linalg
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.runs.model_check import random_state


@pytest.fixture(scope="module")
def parts(config, robot):
    layout = ParamLayout.for_arms(config.m)
    t = ca.SX.sym("t")
    q = ca.SX.sym("q", robot.nq)
    p = ca.SX.sym("p", layout.size)
    P = layout.unpack(p)
    r, K, s_l, C2 = robot.kinematics(q)
    I = criterion.criterion_vector(t, q, s_l, P, config.m)
    W = criterion.W_matrix(C2, P["b"], config.m)
    L = criterion.least_squares_L(C2, P["b"], I)
    kap = criterion.kappa(K, linalg.ldl(K @ K.T), L, P["alpha"])
    return ca.Function("parts", [t, q, p], [I, W, L, kap, K])


@pytest.mark.parametrize("task", ["ok-straight", "ok-spin", "adjust"])
def test_L_equals_the_pseudoinverse_solution_of_eq_20(config, parts, task):
    rng = np.random.default_rng(10)
    p = task_parameters(config, config.task(task))
    for _ in range(50):
        q = random_state(config, rng)
        I, W, L, _, _ = (np.asarray(v) for v in parts(rng.uniform(0, 10), q, p))
        assert W.shape == (15, 14)
        np.testing.assert_allclose(L.ravel(), np.linalg.pinv(W) @ I.ravel(), rtol=1e-10, atol=1e-12)


def test_kappa_lies_in_the_null_space_of_K(config, parts):
    rng = np.random.default_rng(11)
    p = task_parameters(config, config.task("ok-straight"))
    for _ in range(50):
        q = random_state(config, rng)
        _, _, _, kap, K = (np.asarray(v) for v in parts(rng.uniform(0, 10), q, p))
        assert np.linalg.norm(K @ kap) <= 1e-10 * max(1.0, np.linalg.norm(kap))


def test_kappa_is_alpha_times_the_projected_L(config, parts):
    q = random_state(config, np.random.default_rng(12))
    p = task_parameters(config, config.task("ok-straight"))
    _, _, L, kap, K = (np.asarray(v) for v in parts(9.0, q, p))
    proj = np.eye(14) - np.linalg.pinv(K) @ K
    np.testing.assert_allclose(kap.ravel(), 10.0 * proj @ L.ravel(), rtol=1e-9, atol=1e-12)


def test_criterion_asks_for_velocities_that_reduce_each_error(config, parts):
    """Rows of Eq. 18: s_l towards (x_p, y_p), sign(b) phi_l + phi_r towards 0, theta towards theta_p."""
    task = config.task("adjust")
    p = task_parameters(config, task)
    q = random_state(config, np.random.default_rng(13))
    I = np.asarray(parts(8.0, q, p)[0]).ravel()
    theta = q[5:]
    target = np.r_[task.target.theta_lp, task.target.theta_rp]
    assert np.all(np.sign(I[3:]) == -np.sign(theta - target))
    assert np.sign(I[2]) == -np.sign(np.sign(task.gains.b) * q[3] + q[4])


def test_sampled_rates_equal_the_continuous_ones_as_h_goes_to_zero(config):
    layout = ParamLayout.for_arms(config.m)
    p = ca.DM(task_parameters(config, config.task("adjust")))
    P = layout.unpack(p)
    cont = [float(k) for k in criterion.criterion_gains(ca.DM(10.0), P, 0.0)]
    prev = None
    for h in (1e-5, 1e-6, 1e-7, 1e-8):  # adjust asks alpha lambda1 g(10) ~ 1.5e4 1/s
        samp = [float(k) for k in criterion.criterion_gains(ca.DM(10.0), P, h)]
        dev = max(abs(a - b) / b for a, b in zip(samp, cont))
        assert all(0 < a <= b for a, b in zip(samp, cont))   # never more than the continuous rate
        if prev is not None:
            assert dev < prev / 5
        prev = dev
    assert prev < 1e-3


@pytest.mark.parametrize("x", [0.0, 1e-40, 1e-30, 1e-20, 1e-9, 1e-6, 1e-3, 0.5, 1.0, 15.0, 60.0])
def test_the_hold_factor_is_1_minus_exp_over_x_and_1_at_0(x):
    """(1 - exp(-x)) / x without a select: exact to rounding everywhere, 1 at 0 (alpha = 0)."""
    y = ca.SX.sym("x")
    f = ca.Function("hold", [y], [criterion._hold_factor(y)])
    want = 1.0 - x / 2 + x * x / 6 if x < 1e-4 else -np.expm1(-x) / x
    assert float(f(x)) == pytest.approx(want, rel=4e-16, abs=0)


@pytest.mark.parametrize("alpha, lambda2", [(None, None), (0.0, None), (None, 0.0), (3.0, 1e-25)])
def test_the_weighted_rates_are_alpha_times_the_sampled_rates(config, alpha, lambda2):
    """alpha k (1 - exp(-x))/x = (1 - exp(-x))/h, x = h alpha k: the law's alpha L without a floor
    or a division by x; exactly 0 for alpha = 0 or a zero gain."""
    layout = ParamLayout.for_arms(config.m)
    p = task_parameters(config, config.task("adjust"))
    for name, value in (("alpha", alpha), ("lambda2", lambda2)):
        if value is not None:
            p[layout.field(name).offset] = value
    P = layout.unpack(ca.DM(p))
    for t, h in ((10.0, 1e-3), (0.5, 2e-3), (30.0, 1e-3), (10.0, 1e-8)):
        want = [float(P["alpha"]) * float(k) for k in criterion.criterion_gains(ca.DM(t), P, h)]
        got = [float(k) for k in criterion.weighted_gains(ca.DM(t), P, ca.DM(h))]
        for a, b in zip(got, want):
            assert a == pytest.approx(b, rel=1e-14, abs=0)
            assert (a == 0) == (b == 0)


@pytest.mark.parametrize("b", [-1.5, 2.0])
def test_L_turned_with_the_heading_equals_L(config, robot, b):
    """least_squares_L_turned (C2 = R(mu) C0, W'W's wheel block constant) solves Eq. 20 as
    least_squares_L does, to rounding."""
    rng = np.random.default_rng(22)
    C0 = np.asarray(robot.C(np.zeros(robot.nq)))
    for _ in range(30):
        q = random_state(config, rng)
        I = ca.DM(rng.normal(0, 1, 3 + 2 * config.m))
        C2 = robot.C(q)
        want = np.asarray(criterion.least_squares_L(C2, ca.DM(b), I)).ravel()
        got = np.asarray(criterion.least_squares_L_turned(ca.DM(np.cos(q[2])), ca.DM(np.sin(q[2])), C0, ca.DM(b), I))
        np.testing.assert_allclose(got.ravel(), want, rtol=1e-13, atol=1e-13)
