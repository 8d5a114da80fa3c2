"""Tests of the C harness (firmware_sim/harness/harness.c): the closed loop equals the Python backend,
memory is clean under valgrind, timing and pacing are reported, bad arguments are refused."""

from __future__ import annotations

import json
import shutil
import subprocess
import time

import numpy as np
import pytest

from pcvcc.backends.c import run_c
from pcvcc.tasks.log import RunLog, log_columns
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task

TOL = 1e-9


def _harness(c_model, *args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(c_model.build.harness), *args], capture_output=True, text=True, **kw)


def test_whole_ok_straight_run_equals_the_python_backend_at_every_step(config, c_model):
    setup = setup_task(config, "ok-straight")
    c = run_c(setup, generated_root=c_model.generated_root, build_root=c_model.build_root)
    py = run_python(setup)
    assert c.data.shape == py.data.shape == (10001, len(log_columns(config.m)))
    for j, name in enumerate(log_columns(config.m)):
        np.testing.assert_allclose(c.data[:, j], py.data[:, j], rtol=0, atol=TOL,
                                   err_msg=f"column {name}: C harness vs run_python")
    assert c.meta["backend"] == "c" and c.meta["c_timing"]["calls"] == 10001


@pytest.mark.parametrize("plant", ["age1-2-known", "age1-2-unknown", "dropout", "jitter", "accel-limit", "slip-localiser"])
def test_on_the_plants_of_what_robots_do_the_harness_equals_the_python_backend_bit_for_bit(config, c_model, plant):
    # 600 periods: ages of 1 and 2, a dozen dropouts, jittered periods, servos ramping from rest
    setup = setup_task(config, "ok-straight", plant=plant)
    c = run_c(setup, steps=600, generated_root=c_model.generated_root, build_root=c_model.build_root)
    py = run_python(setup, steps=600)
    assert c.data.shape == py.data.shape == (601, len(log_columns(config.m)))
    for j, name in enumerate(log_columns(config.m)):
        if name.startswith("r[") or name == "track_err":   # the true r: Pinocchio's in Python, the generated C's
            np.testing.assert_allclose(c.data[:, j], py.data[:, j], rtol=0, atol=1e-15, err_msg=name)
        else:   # the same world, the same random draws, the same step: to the bit
            assert c.data[:, j].tobytes() == py.data[:, j].tobytes(), name
    if plant == "jitter":   # the controller read the true, jittered time
        steps = np.diff(c.col("t")) / config.period
        assert np.all(np.abs(steps - 1) <= 0.1) and steps.std() > 0.03


def test_log_csv_has_the_python_header_and_one_row_per_period(c_model, tmp_path, config):
    out = tmp_path / "log.csv"
    done = _harness(c_model, "--task", "hexagon", "--scheme", "min-norm", "--steps", "25", "--out", str(out))
    assert done.returncode == 0, done.stderr
    lines = out.read_text().splitlines()
    assert lines[0] == ",".join(log_columns(config.m)) and len(lines) == 1 + 26
    log = RunLog.read_csv(out, config.m)
    np.testing.assert_array_equal(log.col("t"), np.arange(26) * 1e-3)
    assert not (tmp_path / "log.csv.tmp").exists()


def test_harness_runs_clean_under_valgrind_memcheck(c_model, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind not installed")
    done = subprocess.run(
        ["valgrind", "-q", "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
         "--show-leak-kinds=all", str(c_model.build.harness), "--task", "ok-straight", "--steps", "200",
         "--out", str(tmp_path / "log.csv"), "--timing", str(tmp_path / "timing.json")],
        capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "==" not in done.stderr, done.stderr  # -q: valgrind prints only when it finds something
    assert len((tmp_path / "log.csv").read_text().splitlines()) == 1 + 201


def test_timing_reports_min_median_p99_max_of_every_controller_call(c_model, tmp_path):
    done = _harness(c_model, "--task", "adjust", "--steps", "300", "--out", str(tmp_path / "log.csv"),
                    "--timing", str(tmp_path / "timing.json"))
    assert done.returncode == 0, done.stderr
    timing = json.loads((tmp_path / "timing.json").read_text())
    ns = timing["step_ns"]
    assert timing["calls"] == 301 and timing["realtime"] is False and timing["missed_deadlines"] == 0
    assert 0 < ns["min"] <= ns["median"] <= ns["p99"] <= ns["max"]
    assert "controller calls: min" in done.stderr and "p99" in done.stderr


def test_realtime_paces_each_period_on_the_monotonic_clock(c_model, tmp_path):
    steps = 100
    start = time.monotonic()
    done = _harness(c_model, "--task", "ok-straight", "--steps", str(steps), "--realtime",
                    "--out", str(tmp_path / "log.csv"), "--timing", str(tmp_path / "timing.json"))
    elapsed = time.monotonic() - start
    assert done.returncode == 0, done.stderr
    timing = json.loads((tmp_path / "timing.json").read_text())
    assert timing["realtime"] is True and 0 <= timing["missed_deadlines"] <= steps
    assert elapsed >= steps * 1e-3, f"{steps} periods of 1 ms took only {elapsed:.4f} s"


@pytest.mark.parametrize("args", [
    [], ["--task"], ["--task", "nope"], ["--task", "ok-straight", "--scheme", "fast"],
    ["--task", "ok-straight", "--steps", "-1"], ["--task", "ok-straight", "--steps", "12x"],
    ["--task", "ok-straight", "--steps", "10001"], ["--task", "ok-straight", "--bogus"], ["ok-straight"],
], ids=lambda a: " ".join(a) or "none")
def test_bad_arguments_print_usage_and_exit_non_zero(c_model, args):
    done = _harness(c_model, *args)
    assert done.returncode == 2
    assert "error:" in done.stderr and "usage:" in done.stderr
    assert done.stdout == ""


def test_help_prints_usage_on_stdout_and_exits_zero(c_model):
    done = _harness(c_model, "--help")
    assert done.returncode == 0 and "usage:" in done.stdout and "--realtime" in done.stdout


def test_an_unwritable_log_fails_without_leaving_a_file(c_model, tmp_path):
    target = tmp_path / "missing-dir" / "log.csv"
    done = _harness(c_model, "--task", "ok-straight", "--steps", "3", "--out", str(target))
    assert done.returncode == 1 and "cannot open" in done.stderr
    assert not target.parent.exists()
