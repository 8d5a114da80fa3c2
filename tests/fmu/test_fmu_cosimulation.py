"""The FMU co-simulated by fmpy: ok-straight equals the C harness and the Python backend at
1 kHz, and run_python(hold=10) with a 10 ms communication step; fmpy.simulate_fmu runs it from a
CSV; rolling back with get/set FMU state repeats a run; `fmpy compile` rebuilds it from sources/."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_csv, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy import extract, read_model_description

from pcvcc.cli import main
from pcvcc.codegen import fmu as fmu_module
from pcvcc.codegen.load import CompiledFunction, load_library
from pcvcc.errors import ConfigError
from pcvcc.backends import c as c_backend
from pcvcc.backends.c import run_c
from pcvcc.backends.fmu import run_fmu
from pcvcc.tasks.log import RunLog, log_columns
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import hold_periods, setup_task
from pcvcc.runs.metrics import run_metrics

TOL = 1e-9
H = 1e-3


@pytest.fixture(scope="module")
def setup(config):
    return setup_task(config, "ok-straight")


@pytest.fixture(scope="module")
def python_1khz(setup):
    return run_python(setup)


def _assert_logs_equal(a: RunLog, b: RunLog, what: str, m: int) -> None:
    assert a.data.shape == b.data.shape, what
    for j, name in enumerate(log_columns(m)):
        np.testing.assert_allclose(a.data[:, j], b.data[:, j], rtol=0, atol=TOL, err_msg=f"column {name}: {what}")


def _run_fmu(setup, c_model, fmu_path, hold=1) -> RunLog:
    return run_fmu(setup, hold=hold, generated_root=c_model.generated_root, fmu_path=fmu_path)


def test_ok_straight_at_1khz_equals_the_c_harness_and_the_python_backend_at_every_step(
        config, setup, c_model, fmu_model, python_1khz):
    fmu = _run_fmu(setup, c_model, fmu_model.path)
    c = run_c(setup, generated_root=c_model.generated_root, build_root=c_model.build_root)
    assert fmu.data.shape == (10001, len(log_columns(config.m)))
    _assert_logs_equal(fmu, c, "FMU vs C harness", config.m)
    _assert_logs_equal(fmu, python_1khz, "FMU vs run_python", config.m)
    assert fmu.meta["backend"] == "fmu" and fmu.meta["hold"] == 1 and "stopped" not in fmu.meta
    assert not np.any(fmu.col("fault"))


def test_ok_straight_with_a_10ms_communication_step_equals_run_python_holding_10_periods(
        config, setup, c_model, fmu_model):
    fmu = _run_fmu(setup, c_model, fmu_model.path, hold=10)
    py = run_python(setup, hold=10)
    assert fmu.data.shape == (1001, len(log_columns(config.m)))
    np.testing.assert_array_equal(fmu.col("t"), np.arange(1001) * 10 * H)
    _assert_logs_equal(fmu, py, "FMU (10 ms doStep) vs run_python(hold=10)", config.m)
    assert py.meta["hold"] == 10 and fmu.meta["comm_step_s"] == pytest.approx(0.01)
    # each doStep's command is designed for the 10 ms it is held: the loop tracks, off its bounds
    # (the 1 ms law held 10 ms flipped its joint rates every step: 3.9e-2 m)
    summary = run_metrics(fmu, setup.task)
    assert summary["max_track_err"] <= 1e-3 and summary["bound_share"] <= 0.01 and summary["fault_bits"] == 0


def test_run_python_hold_of_one_period_is_the_harness_loop(setup, python_1khz):
    assert run_python(setup, hold=1).data.tobytes() == python_1khz.data.tobytes()


@pytest.mark.parametrize("comm_step", [0.0015, 0.0, -0.01, float("nan"), 0.0004])
def test_a_communication_step_that_is_not_a_whole_number_of_periods_is_refused(setup, comm_step):
    with pytest.raises(ConfigError, match="whole number of control periods"):
        hold_periods(setup, comm_step)


def test_run_backend_fmu_with_a_comm_step_writes_the_usual_summary(config, c_model, fmu_model, tmp_path, capsys,
                                                                    monkeypatch):
    monkeypatch.setattr(c_backend, "default_generated_root", lambda cfg: c_model.generated_root)
    monkeypatch.setattr(fmu_module, "default_fmu_path", lambda name: fmu_model.path)
    assert main(["run", "ok-straight", "--backend", "fmu", "--comm-step", "0.01", "--json", "--no-plots",
                 "--out", str(tmp_path)]) == 0
    printed = json.loads(capsys.readouterr().out)
    folder = tmp_path / config.name / "ok-straight-pcvcc-fmu-hold10"
    assert json.loads((folder / "results.json").read_text()) == printed
    assert (printed["backend"], printed["hold_periods"], printed["fmu"]["guid"]) == ("fmu", 10, fmu_model.guid)
    assert RunLog.read_csv(folder / "log.csv", config.m).data.shape == (1001, len(log_columns(config.m)))


def test_the_c_backend_refuses_a_communication_step(tmp_path, capsys):
    assert main(["run", "ok-straight", "--backend", "c", "--comm-step", "0.01", "--no-plots",
                 "--out", str(tmp_path)]) == 2
    assert "steps every period" in capsys.readouterr().err


def _write_csv(path, columns: dict[str, np.ndarray]) -> np.ndarray:
    names = list(columns)
    rows = np.column_stack([columns[n] for n in names])
    with open(path, "w") as fh:
        fh.write(",".join(names) + "\n")
        for row in rows:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    return read_csv(str(path))


def _vector(result: np.ndarray, name: str, n: int) -> np.ndarray:
    return np.column_stack([result[f"{name}[{i + 1}]"] for i in range(n)])


def test_simulate_fmu_with_the_harness_trajectory_from_a_csv_reproduces_the_harness_outputs(
        config, c_model, fmu_model, tmp_path):
    steps = 300
    done = subprocess.run([str(c_model.build.harness), "--task", "ok-straight", "--steps", str(steps),
                           "--out", str(tmp_path / "harness.csv")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    log = RunLog.read_csv(tmp_path / "harness.csv", config.m)
    q = log.data[:, 1:1 + 17]
    columns = {"time": log.col("t"), **{f"q[{i + 1}]": q[:, i] for i in range(q.shape[1])},
               "seq": np.arange(1, steps + 2)}
    n = config.n_omega
    result = simulate_fmu(str(fmu_model.path), input=_write_csv(tmp_path / "in.csv", columns), output_interval=H,
                          stop_time=steps * H, output=[f"omega[{i + 1}]" for i in range(n)]
                          + [f"active[{i + 1}]" for i in range(n)] + ["fault"])
    # the result's row at t_{k+1} holds the outputs of doStep(t_k): the step on q(t_k)
    assert len(result) == steps + 1
    np.testing.assert_allclose(_vector(result, "omega", n)[1:], log.block("omega")[:-1], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(_vector(result, "active", n)[1:], log.block("active")[:-1])
    assert not np.any(result["fault"])


def test_simulate_fmu_with_path_inputs_from_a_csv_equals_the_compiled_step_looped(config, setup, c_model,
                                                                                 fmu_model, tmp_path):
    steps = 200
    t = np.arange(steps + 1) * H
    paths = [[np.asarray(v).ravel() for v in setup.path(tk)] for tk in t]
    r_p, dr_p = np.array([p[0] for p in paths]), np.array([p[1] for p in paths])
    columns = {"time": t, **{f"q[{i + 1}]": np.full(steps + 1, setup.q0[i]) for i in range(len(setup.q0))},
               **{f"r_p[{i + 1}]": r_p[:, i] for i in range(6)}, **{f"dr_p[{i + 1}]": dr_p[:, i] for i in range(6)},
               "seq": np.arange(1, steps + 2)}
    n = config.n_omega
    result = simulate_fmu(str(fmu_model.path), input=_write_csv(tmp_path / "in.csv", columns), output_interval=H,
                          stop_time=steps * H, start_values={"task": 0},
                          output=[f"omega[{i + 1}]" for i in range(n)] + ["track_err", "fault"])
    step = CompiledFunction(load_library(c_model.build.library), "sim_step_tracking")
    s, mem = np.zeros(6), setup.initial_memory()
    expected = []
    for k in range(steps):
        omega, s, mem, fault, err, *_ = step(t[k], setup.q0, s, r_p[k], dr_p[k], setup.params, k + 1, 1, mem)
        expected.append(np.concatenate([omega, err, fault]))
    expected = np.array(expected)
    np.testing.assert_allclose(_vector(result, "omega", n)[1:], expected[:, :n], rtol=0, atol=1e-12)
    np.testing.assert_allclose(result["track_err"][1:], expected[:, n], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(result["fault"][1:], expected[:, n + 1])
    assert np.max(np.abs(expected[:, :n])) > 0  # the robot does move


def _slave(fmu_path, tmp_path):
    md = read_model_description(str(fmu_path))
    unzipdir = extract(str(fmu_path), unzipdir=str(tmp_path / "unzipped"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="rollback")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return slave, vr


def test_set_fmu_state_rolls_back_and_a_deserialized_state_repeats_the_run(config, setup, fmu_model, tmp_path):
    slave, vr = _slave(fmu_model.path, tmp_path)
    vr_q = [vr[f"q[{i + 1}]"] for i in range(len(setup.q0))]
    vr_out = [vr[f"omega[{i + 1}]"] for i in range(config.n_omega)] + [vr[f"s[{i + 1}]"] for i in range(6)]
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()

    def run(n0: int, n1: int) -> np.ndarray:
        out = []
        for n in range(n0, n1):
            slave.setReal(vr_q, list(setup.q0 + 1e-3 * n))
            slave.setInteger([vr["seq"]], [n + 1])
            slave.doStep(n * 2 * H, 2 * H)
            out.append(slave.getReal(vr_out))
        return np.array(out)

    run(0, 5)
    state = slave.getFMUstate()
    serialized = slave.serializeFMUstate(state)
    first = run(5, 12)
    slave.setFMUstate(state)
    assert np.array_equal(run(5, 12), first)
    restored = slave.deSerializeFMUstate(serialized)
    slave.setFMUstate(restored)
    assert np.array_equal(run(5, 12), first)
    slave.freeFMUstate(state)
    slave.freeFMUstate(restored)
    slave.terminate()
    slave.freeInstance()


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy compile needs cmake")
def test_an_fmu_rebuilt_from_its_sources_by_fmpy_compile_passes_the_1khz_test(config, setup, c_model, fmu_model,
                                                                               python_1khz, tmp_path):
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(fmu_model.path) as src, zipfile.ZipFile(rebuilt, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if not info.filename.startswith("binaries/"):  # only sources/ left to build from
                dst.writestr(info, src.read(info))
    done = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(rebuilt)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    with zipfile.ZipFile(rebuilt) as zf:
        assert f"binaries/linux64/{fmu_model.model_identifier}.so" in zf.namelist()
    log = run_fmu(setup, generated_root=c_model.generated_root, fmu=rebuilt)  # run as it is, not re-exported
    assert log.meta["fmu"]["path"] == str(rebuilt.resolve())
    _assert_logs_equal(log, python_1khz, "FMU rebuilt by fmpy compile vs run_python", config.m)
