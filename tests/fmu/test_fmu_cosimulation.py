"""The FMUs co-simulated by fmpy against the Python plant: ok-straight at 1 kHz equals the C harness
and the Python backend, and FMI 3.0 equals FMI 2.0 bit for bit; sub-period and irregular
communication steps give the 1 kHz run at the sample instants; a doStep of k periods equals k
one-period doSteps with the inputs held; longer steps run; a model generated at a slower rate
tracks at its own step; fmpy.simulate_fmu runs it from a CSV; rolling back with get/set FMU state
repeats a run; two instances in one process; `fmpy compile` rebuilds it from sources/."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_csv, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

from pcvcc.backends import c as c_backend
from pcvcc.backends.c import run_c
from pcvcc.backends.fmu import communication_points, given_fmu, prepare_fmu, run_fmu
from pcvcc.backends.fmu_slave import FmuSlave
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import hold_periods, setup_task
from pcvcc.cli import main
from pcvcc.codegen import fmu_export as fmu_module
from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.controller.faults import FAULT_OSCILLATION, FAULT_TRACKING, STOPPING_FAULTS
from pcvcc.errors import ConfigError
from pcvcc.runs.metrics import run_metrics
from pcvcc.tasks.log import RunLog, log_columns

TOL = 1e-9
H = 1e-3


def _exported(setup, c_model, model):
    """The session's FMU `model` (fmu_model, fmu3_model) as a run names it, for `setup`'s model."""
    return prepare_fmu(setup, generated_root=c_model.generated_root, fmu_path=model.path, fmi=model.fmi)


@pytest.fixture(scope="module")
def setup(config):
    return setup_task(config, "ok-straight")


@pytest.fixture(scope="module")
def python_1khz(setup):
    return run_python(setup)


@pytest.fixture(scope="module")
def fmi2_1khz(setup, c_model, fmu_model):
    return run_fmu(setup, _exported(setup, c_model, fmu_model))


def _assert_logs_equal(a: RunLog, b: RunLog, what: str, m: int) -> None:
    assert a.data.shape == b.data.shape, what
    for j, name in enumerate(log_columns(m)):
        np.testing.assert_allclose(a.data[:, j], b.data[:, j], rtol=0, atol=TOL, err_msg=f"column {name}: {what}")


def test_ok_straight_at_1khz_equals_the_c_harness_and_the_python_backend_at_every_step(
        config, setup, c_model, fmi2_1khz, python_1khz):
    c = run_c(setup, generated_root=c_model.generated_root, build_root=c_model.build_root)
    assert fmi2_1khz.data.shape == (10001, len(log_columns(config.m)))
    _assert_logs_equal(fmi2_1khz, c, "FMU vs C harness", config.m)
    assert fmi2_1khz.data.tobytes() == python_1khz.data.tobytes()   # the same plant, to the bit
    assert fmi2_1khz.meta["backend"] == "fmu" and fmi2_1khz.meta["comm_step_s"] == H and "stopped" not in fmi2_1khz.meta
    assert not np.any(fmi2_1khz.col("fault"))


def test_on_a_late_lagging_noisy_plant_the_fmu_equals_the_python_backend_bit_for_bit(config, c_model, fmu_model):
    # the reading repeats its seq while the delay line fills: seq armed from the first (start 0)
    noisy = setup_task(config, "ok-straight", plant="delay1-lag5-noise")
    log = run_fmu(noisy, _exported(noisy, c_model, fmu_model))
    assert log.data.tobytes() == run_python(noisy).data.tobytes()


@pytest.mark.parametrize("plant", ["age1-2-known", "dropout", "accel-limit", "slip-localiser"])
def test_issue_20s_plants_through_the_fmu_equal_the_python_backend_bit_for_bit(config, c_model, fmu_model, plant):
    # the master sets each reading's age (the FMU's input `age`) and repeats a missing one's seq;
    # the Python world's servo limit and slip close the loop as in the Python backend
    setup = setup_task(config, "ok-straight", plant=plant)
    log = run_fmu(setup, _exported(setup, c_model, fmu_model), comm_points=np.arange(401) * H)
    assert log.data.tobytes() == run_python(setup, steps=400).data.tobytes()


def test_a_jittery_plant_runs_through_the_fmu_as_in_python_to_the_bit(config, c_model, fmu_model, first_second):
    # the master steps the FMU at the plant's true instants (output_hold = point), one doStep per
    # jittered period: the step gets the same t, readings and memory as the Python backend's
    jittery = first_second(config, "ok-straight", "jitter")
    log = run_fmu(jittery, _exported(jittery, c_model, fmu_model))
    python = run_python(jittery)
    assert log.meta["output_hold"] == "point" and len(np.unique(np.round(np.diff(log.col("t")), 12))) > 100
    assert log.data.tobytes() == python.data.tobytes()
    with pytest.raises(ConfigError, match="jitters its periods"):
        run_fmu(jittery, _exported(jittery, c_model, fmu_model), comm_step=0.01)

def test_the_fmi3_fmu_equals_the_fmi2_fmu_bit_for_bit_at_1khz(setup, c_model, fmu3_model, fmi2_1khz):
    fmi3 = run_fmu(setup, _exported(setup, c_model, fmu3_model))
    assert fmi3.meta["fmi"] == 3 and fmi3.meta["fmu"]["guid"] == fmu3_model.guid
    assert fmi3.data.shape == fmi2_1khz.data.shape and fmi3.data.tobytes() == fmi2_1khz.data.tobytes()


def _on_grid(t: np.ndarray) -> np.ndarray:
    return np.abs(t / H - np.round(t / H)) < 1e-9


def test_half_period_communication_steps_give_the_1khz_run_at_the_sample_instants(
        config, setup, c_model, fmu_model, python_1khz):
    log = run_fmu(setup, _exported(setup, c_model, fmu_model), comm_step=H / 2)
    t = log.col("t")
    assert log.data.shape[0] == 20001 and log.meta["comm_step_s"] == H / 2
    assert log.data[_on_grid(t)].tobytes() == python_1khz.data.tobytes()
    # between the instants the outputs are held: each off-grid row has its instant's omega
    omega = log.block("omega")
    np.testing.assert_array_equal(omega[1::2], omega[0::2][:-1])


def test_irregular_sub_period_steps_that_hit_every_instant_give_the_1khz_run_there(
        setup, c_model, fmu3_model, python_1khz):
    rng = np.random.default_rng(12)
    points = [0.0]
    for k in range(setup.steps):   # each period cut at 0 to 2 random points, ~1.7e-4 s to 9.5e-4 s
        cuts = np.sort(rng.uniform(0.05, 0.95, rng.integers(0, 3)))
        points += list((k + cuts) * H) + [(k + 1) * H]
    points = np.array(points)
    log = run_fmu(setup, _exported(setup, c_model, fmu3_model), comm_points=points)
    assert len(points) > 1.5 * setup.steps and log.data.shape[0] == len(points)
    assert log.data[_on_grid(points)].tobytes() == python_1khz.data.tobytes()


@pytest.mark.parametrize("k", [3, 16])
@pytest.mark.parametrize("armed", [False, True], ids=["seq-left-alone", "seq-driven"])
def test_a_do_step_of_k_periods_equals_k_one_period_steps_with_the_inputs_held(any_fmu, setup, k, armed):
    # a zero-order-hold master at k h and one at h that sets the same inputs only every k periods
    outputs = ("omega", 14), ("s", 6), ("fault", 1), ("track_err", 1), ("active", 14)
    with FmuSlave(any_fmu.path, instance="long") as long, FmuSlave(any_fmu.path, instance="short") as short:
        for slave in (long, short):   # (a stale measurement would stop both the same way: not that here)
            slave.start(0.0, {"task": 1, "stale_periods": 1000})
        t, moved = 0.0, False
        for m in range(12):
            q = setup.q0 + 1e-4 * m
            for slave in (long, short):
                slave.set("q", q)
                if armed:
                    slave.set("seq", m + 1)
            long.do_step(t, k * H)
            for j in range(k):
                short.do_step(t + j * H, H)
            t += k * H
            for name, n in outputs:
                np.testing.assert_array_equal(long.get(name, n), short.get(name, n), err_msg=f"{name} after {m}")
            moved |= bool(np.any(long.get("omega", 14) != 0.0))
        assert moved   # the outputs compared are not all zeros


def test_with_on_fault_end_the_run_ends_at_the_first_stop_with_its_message(config, c_model, fmu_model):
    # the paper's law on a measurement two periods old oscillates and is stopped at about 0.12 s
    late = setup_task(config, "ok-straight", plant="delay2-uncompensated")
    log = run_fmu(late, _exported(late, c_model, fmu_model), on_fault="end")
    go_on = run_fmu(late, _exported(late, c_model, fmu_model))
    n = log.data.shape[0]
    assert n < 1000 and log.col("fault")[-1] and not np.any(log.col("fault")[:-1].astype(int) & STOPPING_FAULTS)
    assert "the FMU ends the run there (on_fault = end)" in log.meta["stopped"]
    assert go_on.data.shape[0] == 10001 and "stopped" not in go_on.meta
    assert go_on.data[:n].tobytes() == log.data.tobytes()   # the same run up to the stop


def test_long_communication_steps_run_to_the_end(setup, c_model, fmu_model):
    # output_hold = instant (a generic master's default): the FMU accepts them; the plant sees only
    # each step's last instant's command, and the 1 kHz law does not hold (see the README)
    log = run_fmu(setup, _exported(setup, c_model, fmu_model), comm_step=0.016, output_hold="instant")
    np.testing.assert_allclose(log.col("t")[[0, -2, -1]], [0.0, 624 * 0.016, 10.0], rtol=0, atol=1e-12)
    assert log.data.shape[0] == 626 and log.meta["comm_step_s"] == 0.016 and log.meta["output_hold"] == "instant"
    assert run_metrics(log, setup.task)["fault_bits"] & (FAULT_TRACKING | FAULT_OSCILLATION)


def test_a_10ms_master_step_with_output_hold_step_tracks_as_the_held_python_loop(setup, c_model, fmu_model):
    # this master holds each output over its step, so it tells the FMU (output_hold = step): one
    # command per doStep designed for its 10 periods, the Python backend's hold = 10, bit for bit
    log = run_fmu(setup, _exported(setup, c_model, fmu_model), comm_step=0.01)
    assert log.meta["output_hold"] == "step"
    assert log.data.tobytes() == run_python(setup, hold=10).data.tobytes()
    summary = run_metrics(log, setup.task)
    assert summary["max_track_err"] <= 1e-3 and summary["bound_share"] <= 0.01 and summary["fault_bits"] == 0


def test_a_model_generated_at_100_hz_tracks_at_a_10ms_communication_step(config, tmp_path):
    # a controller for a 10 ms loop is a model at 100 Hz (what `hold` designed a 1 kHz step for)
    slow = setup_task(config, "ok-straight", rate_hz=100.0)
    fmu = prepare_fmu(slow, generated_root=tmp_path / "generated", fmu_path=tmp_path / "slow.fmu")
    log = run_fmu(slow, fmu, comm_step=0.01)
    summary = run_metrics(log, slow.task)
    assert log.data.shape[0] == 1001
    assert summary["max_track_err"] <= 1e-3 and summary["bound_share"] <= 0.01 and summary["fault_bits"] == 0


def test_run_python_holding_10_periods_still_designs_each_command_for_its_hold(config, setup):
    py = run_python(setup, hold=10)
    assert py.data.shape == (1001, len(log_columns(config.m))) and py.meta["hold"] == 10
    np.testing.assert_array_equal(py.col("t"), np.arange(1001) * 10 * H)
    summary = run_metrics(py, setup.task)
    assert summary["max_track_err"] <= 1e-3 and summary["bound_share"] <= 0.01 and summary["fault_bits"] == 0


def test_run_python_hold_of_one_period_is_the_harness_loop(setup, python_1khz):
    assert run_python(setup, hold=1).data.tobytes() == python_1khz.data.tobytes()


@pytest.mark.parametrize("hold", [0, -1, 1.5, True])
def test_a_hold_that_is_not_a_whole_number_of_periods_is_refused(hold):
    with pytest.raises(ConfigError, match="whole number of periods"):
        hold_periods(hold)


@pytest.mark.parametrize("comm_step", [0.0, -0.01, float("nan"), float("inf")])
def test_a_communication_step_that_is_not_a_positive_time_is_refused(setup, comm_step):
    with pytest.raises(ConfigError, match="positive number of seconds"):
        communication_points(setup, comm_step)


def test_communication_points_end_at_the_tasks_end(setup):
    np.testing.assert_allclose(communication_points(setup, 0.0015)[-2:], [6666 * 0.0015, 10.0], rtol=0, atol=1e-12)
    assert len(communication_points(setup, H / 2)) == 20001


def test_run_backend_fmu_with_a_comm_step_and_fmi_3_writes_the_usual_summary(config, c_model, fmu3_model, tmp_path,
                                                                              capsys, monkeypatch):
    monkeypatch.setattr(c_backend, "default_generated_root", lambda cfg: c_model.generated_root)
    monkeypatch.setattr(fmu_module, "default_fmu_path", lambda name, fmi=2: fmu3_model.path)
    status = main(["run", "ok-straight", "--backend", "fmu", "--comm-step", "0.016", "--fmi", "3", "--json",
                   "--no-plots", "--out", str(tmp_path)])
    printed = json.loads(capsys.readouterr().out)
    assert status == (3 if printed["final_fault"] & STOPPING_FAULTS else 0)   # 3: it ended with the robot stopped
    folder = tmp_path / config.name / "ok-straight-pcvcc-fmu-comm0.016s-fmi3"
    assert json.loads((folder / "results.json").read_text()) == printed
    assert (printed["backend"], printed["comm_step_s"], printed["fmi"]) == ("fmu", 0.016, 3)
    assert printed["output_hold"] == "step" and printed["final_fault"] == 0   # 16 whole periods, this master holds
    assert printed["fmu"]["guid"] == fmu3_model.guid
    assert RunLog.read(folder / "log.npz").data.shape == (626, len(log_columns(config.m)))


@pytest.mark.parametrize("args, text", [
    (["--backend", "c", "--comm-step", "0.01"], "the c backend steps every period"),
    (["--backend", "python", "--comm-step", "0.01"], "--hold K runs the step designed for K held periods"),
    (["--backend", "fmu", "--hold", "10"], "--hold is the python backend's"),
    (["--backend", "python", "--fmi", "3"], "--fmi picks the fmu backend's FMU"),
    (["--backend", "c", "--output-hold", "step"], "--output-hold is the fmu backend's FMU parameter"),
    (["--backend", "fmu", "--comm-step", "0"], "must be a positive number of seconds"),
])
def test_a_step_option_the_backend_does_not_take_is_one_line_exit_2(tmp_path, capsys, args, text):
    assert main(["run", "ok-straight", *args, "--no-plots", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert text in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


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
                          stop_time=steps * H, start_values={"task": 1},
                          output=[f"omega[{i + 1}]" for i in range(n)] + [f"active[{i + 1}]" for i in range(n)]
                          + ["fault"])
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
    # the path comes from the inputs by default (task = inputs)
    result = simulate_fmu(str(fmu_model.path), input=_write_csv(tmp_path / "in.csv", columns), output_interval=H,
                          stop_time=steps * H, output=[f"omega[{i + 1}]" for i in range(n)] + ["track_err", "fault"])
    step = CompiledFunction(load_library(c_model.build.library), "sim_step_tracking")
    s, mem = np.zeros(6), setup.initial_memory()
    expected = []
    for k in range(steps):
        # STEP_IN's order: t, q, age, seq, r_p, dr_p, ddr_p, p, hold, s, mem (age -1: a fresh reading;
        # ddr_p 0: the FMU's input left alone)
        omega, s, mem, fault, err, *_ = step(t[k], setup.q0, -1.0, k + 1, r_p[k], dr_p[k], np.zeros(6),
                                             setup.params, 1, s, mem)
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
    slave.setInteger([vr["task"]], [1])
    slave.exitInitializationMode()

    def run(n0: int, n1: int) -> np.ndarray:
        out = []
        for n in range(n0, n1):
            slave.setReal(vr_q, list(setup.q0 + 1e-6 * n))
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
    assert np.any(first[:, :config.n_omega] != 0.0)   # the robot moves: what is repeated is no row of zeros
    slave.freeFMUstate(state)
    slave.freeFMUstate(restored)
    slave.terminate()
    slave.freeInstance()


def test_two_instances_in_one_process_step_interleaved_as_each_alone(any_fmu, setup):
    def drive(slaves, m):
        for slave, offset in slaves:
            slave.set("q", setup.q0 + offset * m)
            slave.do_step(m * H, H)

    with FmuSlave(any_fmu.path, instance="a") as a, FmuSlave(any_fmu.path, instance="b") as b, \
            FmuSlave(any_fmu.path, instance="alone") as alone:
        for slave in (a, b, alone):
            slave.start(0.0, {"task": 1})
        for m in range(40):
            drive([(a, 1e-4), (b, -2e-4)], m)
            drive([(alone, -2e-4)], m)
        np.testing.assert_array_equal(b.get("omega", 14), alone.get("omega", 14))
        assert np.any(a.get("omega", 14) != b.get("omega", 14))


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy compile needs cmake")
def test_an_fmu_rebuilt_from_its_sources_by_fmpy_compile_passes_the_1khz_test(any_fmu, setup, c_model, fmi2_1khz,
                                                                               tmp_path):
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(any_fmu.path) as src, zipfile.ZipFile(rebuilt, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if not info.filename.startswith("binaries/"):  # only sources/ left to build from
                dst.writestr(info, src.read(info))
    done = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(rebuilt)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    platform = "linux64" if any_fmu.fmi == 2 else "x86_64-linux"
    with zipfile.ZipFile(rebuilt) as zf:
        assert f"binaries/{platform}/{any_fmu.model_identifier}.so" in zf.namelist()
    # run as it is, not re-exported
    log = run_fmu(setup, given_fmu(setup, rebuilt, generated_root=c_model.generated_root))
    assert log.meta["fmu"]["path"] == str(rebuilt.resolve()) and log.meta["fmi"] == any_fmu.fmi
    assert log.data.tobytes() == fmi2_1khz.data.tobytes()
