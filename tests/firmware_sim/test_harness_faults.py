"""Faults in the C harness: injected mid-task they stop the robot within one period and tracking
recovers; --stop-on-fault ends the run with the log whole; a one-hour soak stays healthy and is
reproducible to the byte. Joint limits hold in the Python backend too."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from pcvcc.config import load_config
from pcvcc.controller.faults import FAULT_INPUT, FAULT_STALE
from pcvcc.tasks.log import RunLog
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task

NAN_AT, FREEZE_AT, FREEZE_N = 3.0, 6.0, 50


def _harness(c_model, *args):
    return subprocess.run([str(c_model.build.harness), *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def runs(c_model, config, tmp_path_factory):
    """ok-straight clean, and with a NaN in q[8] for one period and a 50-period sensor freeze."""
    out = tmp_path_factory.mktemp("faults")
    clean, faulty = out / "clean.csv", out / "faulty.csv"
    assert _harness(c_model, "--task", "ok-straight", "--out", str(clean)).returncode == 0
    done = _harness(c_model, "--task", "ok-straight", "--out", str(faulty),
                    "--inject-nan", f"{NAN_AT}:q:8", "--freeze", f"{FREEZE_AT}:{FREEZE_N}")
    assert done.returncode == 0, done.stderr
    return RunLog.read_csv(clean, config.m), RunLog.read_csv(faulty, config.m), done.stderr


def test_nan_in_the_measurement_stops_the_robot_in_that_period(runs):
    _, log, _ = runs
    k = int(round(NAN_AT / 1e-3))
    fault = log.col("fault")
    assert fault[k] == FAULT_INPUT and fault[k - 1] == 0 and fault[k + 1] == 0
    assert np.all(log.block("omega")[k] == 0.0)
    np.testing.assert_array_equal(log.block("s")[k + 1], log.block("s")[k])   # s kept


def test_frozen_sensor_stops_the_robot_within_one_period_of_detection(runs, config):
    _, log, _ = runs
    k0 = int(round(FREEZE_AT / 1e-3))
    fault = log.col("fault")
    stale = np.flatnonzero(fault == FAULT_STALE)
    # the sensor repeats from period k0 on; the 10th repeat (stale_periods) is the detection
    assert stale[0] == k0 + config.stale_periods - 1
    assert stale[-1] == k0 + FREEZE_N - 1 and len(stale) == FREEZE_N - config.stale_periods + 1
    assert np.all(log.block("omega")[stale] == 0.0)
    assert fault[k0 + FREEZE_N] == 0


def test_every_fault_change_is_reported_with_its_time(runs):
    _, _, stderr = runs
    assert "t = 3.000000 s (k = 3000): fault code 1 (was 0): non-finite input; robot stopped" in stderr
    assert "fault code 4 (was 0): stale sensor; robot stopped" in stderr
    assert stderr.count(": cleared") == 2


def test_tracking_recovers_to_its_normal_error_after_the_faults(runs):
    clean, faulty, _ = runs
    t = faulty.col("t")
    assert faulty.col("track_err")[t > FREEZE_AT].max() > 1e-3      # the stop cost real error
    late = t > FREEZE_AT + 1.0
    normal = clean.col("track_err")[late].max()
    assert faulty.col("track_err")[late].max() < 2 * normal
    assert faulty.col("track_err")[-1] < 1e-8


def test_stop_on_fault_ends_the_run_with_the_log_written_up_to_the_fault(c_model, config, tmp_path):
    out = tmp_path / "log.csv"
    done = _harness(c_model, "--task", "ok-straight", "--out", str(out), "--stop-on-fault",
                    "--inject-nan", "1.5:r_p:2")
    assert done.returncode == 3
    assert "--stop-on-fault: stopped at t = 1.500000 s with fault code 1" in done.stderr
    log = RunLog.read_csv(out, config.m)
    assert len(log.data) == 1501 and log.col("fault")[-1] == FAULT_INPUT
    assert np.all(log.col("fault")[:-1] == 0)
    assert not (tmp_path / "log.csv.tmp").exists()


@pytest.mark.parametrize("args", [["--inject-nan", "3:x:0"], ["--inject-nan", "3:q:99"], ["--inject-nan", "q"],
                                  ["--freeze", "3:0"], ["--freeze", "-1:5"], ["--log-every", "0"]])
def test_bad_fault_options_get_usage_and_exit_2(c_model, args):
    done = _harness(c_model, "--task", "ok-straight", "--steps", "3", *args)
    assert done.returncode == 2 and "usage:" in done.stderr


def test_fault_paths_run_clean_under_valgrind(c_model, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind not installed")
    done = subprocess.run(
        ["valgrind", "-q", "--error-exitcode=1", "--leak-check=full", str(c_model.build.harness), "--task",
         "ok-straight", "--steps", "120", "--inject-nan", "0.02:s:3", "--freeze", "0.05:30", "--out",
         str(tmp_path / "log.csv")], capture_output=True, text=True)
    assert done.returncode == 0 and "==" not in done.stderr, done.stderr


def test_one_hour_soak_is_healthy_bounded_and_byte_reproducible(c_model, config, tmp_path):
    logs = []
    for i in range(2):
        out = tmp_path / f"soak{i}.csv"
        done = _harness(c_model, "--task", "soak", "--log-every", "100", "--out", str(out))
        assert done.returncode == 0, done.stderr
        assert "fault" not in done.stderr
        logs.append(out)
    assert logs[0].read_bytes() == logs[1].read_bytes()
    log = RunLog.read_csv(logs[0], config.m)
    t, err = log.col("t"), log.col("track_err")
    assert t[-1] == pytest.approx(3600.0) and len(t) == 36001
    assert np.all(log.col("fault") == 0)
    first, last = err[t <= 600].max(), err[t >= 3000].max()
    assert last <= 1.2 * first and first < 3.25e-6   # bounded, and no growth over the hour


def test_a_joint_driven_toward_its_limit_stays_inside_it(tmp_path):
    """State adjustment with a target 0.4 rad past j0's upper limit: the joint stops at the limit."""
    cfg_file = tmp_path / "limit.toml"
    cfg_file.write_text(
        'name = "limit"\nextends = "pcvcc:sim.toml"\n[tasks.limit]\nsolver = "adjust"\nduration = 10.0\n'
        'path = { kind = "none" }\ngains = { lambda1 = 200.0, lambda2 = 0.01, lambda3 = 1.0, b = -1.0, rho = 0.0 }\n'
        'target = { x_p = 0.0, y_p = 0.0, theta_lp = [3.45, -0.67, 0.0, 1.3, 0.0, 0.5], theta_rp = "initial" }\n')
    config = load_config(cfg_file)
    upper = config.theta_max[0]
    log = run_python(setup_task(config, "limit"))
    theta = log.block("theta_l")[:, 0]
    assert theta.max() <= upper + 1e-12
    assert theta[-1] == pytest.approx(upper, abs=1e-9)     # it got there and stopped
    assert np.all(log.col("fault") == 0)
