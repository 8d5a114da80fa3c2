"""The paper's four tasks at 1 kHz with its gains (Section 5), run with the Python backend:
Table 2 beaten, the platform modes, state adjustment and the cooperative hexagon."""

from __future__ import annotations

import numpy as np
import pytest

from pcvcc.runs.metrics import PAPER_PCVCC, TABLE2_KEYS, run_metrics
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task


@pytest.fixture(scope="module")
def runs(config):
    """Each (task, scheme) run once for the module."""
    cache = {}

    def get(task: str, scheme: str = "pcvcc"):
        if (task, scheme) not in cache:
            setup = setup_task(config, task, scheme=scheme)
            log = run_python(setup)
            cache[task, scheme] = (setup, log, run_metrics(log, setup.task))
        return cache[task, scheme]

    return get


def test_tasks_run_at_1khz_for_10s(runs):
    setup, log, _ = runs("ok-straight")
    assert setup.h == 1e-3 and len(log.data) == 10001 and log.col("t")[-1] == pytest.approx(10.0)


@pytest.mark.parametrize("key", TABLE2_KEYS)
def test_ok_straight_beats_every_table2_figure_of_the_pcvcc_row(runs, key):
    _, _, mt = runs("ok-straight")
    assert mt[key] < PAPER_PCVCC[key], f"{key}: {mt[key]:.3e} vs paper {PAPER_PCVCC[key]:.3e}"


def test_min_norm_baseline_leaves_the_platform_off_its_start(runs):
    """The baseline (kappa = 0) tracks the same path but has no criterion: like VOA it drifts."""
    _, _, base = runs("ok-straight", "min-norm")
    _, _, ours = runs("ok-straight", "pcvcc")
    assert np.hypot(base["x_sl_err"], base["y_sl_err"]) > 1e-3
    assert base["final_sp_offset"] > 1e-3
    assert base["max_track_err"] < 1e-5              # it does track: the drift is the point
    for key in ("x_sl_err", "y_sl_err", "theta_l_err", "theta_r_err"):
        assert ours[key] < base[key] / 10


def test_ok_spin_keeps_the_axle_midpoint_within_1mm_while_the_platform_turns(runs):
    _, log, mt = runs("ok-spin")
    travel = np.hypot(log.col("x_sp") - log.col("x_sp")[0], log.col("y_sp") - log.col("y_sp")[0])
    assert travel.max() < 1e-3
    assert mt["max_abs_mu"] > 10 * travel.max()        # it does turn
    assert mt["final_sp_offset"] < 1e-4 and abs(mt["final_mu"]) < 1e-4   # and ends where it started
    assert mt["max_track_err"] < PAPER_PCVCC["max_track_err"]


def test_ok_straight_keeps_the_heading_near_zero_unlike_spin(runs):
    _, _, straight = runs("ok-straight")
    _, _, spin = runs("ok-spin")
    assert straight["max_abs_mu"] < spin["max_abs_mu"] / 10


@pytest.mark.parametrize("task", ["adjust", "adjust-rho0"])
def test_state_adjustment_reaches_the_target_state_by_10s(runs, task):
    setup, log, mt = runs(task)
    tg = setup.task.target
    assert np.hypot(log.col("x_sl")[-1] - tg.x_p, log.col("y_sl")[-1] - tg.y_p) < 1e-2
    theta = np.c_[log.block("theta_l"), log.block("theta_r")][-1]
    assert np.max(np.abs(theta - np.r_[tg.theta_lp, tg.theta_rp])) < 1e-3
    assert mt["max_abs_omega"] <= 1.5 + 1e-12


def test_rho_0_reading_converges_the_joints_within_2s_rho_8_only_near_8s(runs):
    def settle(task):
        setup, log, _ = runs(task)
        tg = setup.task.target
        err = np.max(np.abs(np.c_[log.block("theta_l"), log.block("theta_r")] - np.r_[tg.theta_lp, tg.theta_rp]), axis=1)
        return log.col("t")[np.argmax(err < 1e-3)]

    assert settle("adjust-rho0") < 2.0
    assert 6.0 < settle("adjust") < 9.0


def test_hexagon_keeps_both_arms_within_1um_of_their_halves(runs):
    setup, log, _ = runs("hexagon")
    err = log.block("r") - log.block("r_p")
    assert np.linalg.norm(err[:, 0:3], axis=1).max() < 1e-6
    assert np.linalg.norm(err[:, 3:6], axis=1).max() < 1e-6
    # the halves meet: each hand ends where the other started
    r = log.block("r")
    np.testing.assert_allclose(r[-1, 0:3], r[0, 3:6], atol=1e-6)
    np.testing.assert_allclose(r[-1, 3:6], r[0, 0:3], atol=1e-6)
