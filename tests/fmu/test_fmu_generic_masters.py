"""The FMUs in generic masters, used as a new user would: `fmpy simulate` with no input file and
libcosim (libcosimpy, the Open Simulation Platform's engine) with nothing connected run the
default experiment to its stop time; a scripted input with a stopping fault (NaN into q at
t = 0.1 s) goes on with omega = 0 (on_fault = continue, the default) in both masters, and with
on_fault = end fmpy's result ends at the fault; libcosim's outputs are fmpy's, bit for bit, for the
same inputs. The FMI 3.0 FMU ends its run through terminateSimulation, early when the importer
allows it."""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_csv, read_model_description, simulate_fmu

from pcvcc.backends.fmu_slave import FmuSlave
from pcvcc.codegen.fmu_export import export_fmu
from pcvcc.codegen.generate import generate
from pcvcc.config import load_config

H = 1e-3
T_FAULT = 0.1


def _fmpy_simulate(fmu_path, tmp_path) -> tuple[subprocess.CompletedProcess, dict[str, np.ndarray]]:
    out = tmp_path / "result.csv"
    done = subprocess.run([sys.executable, "-m", "fmpy", "simulate", str(fmu_path), "--output-file", str(out)],
                          capture_output=True, text=True, timeout=300)
    columns: dict[str, list] = {}
    if out.is_file():
        with open(out) as fh:
            for row in csv.DictReader(fh):
                for name, value in row.items():
                    columns.setdefault(name, []).append(value)
    return done, {k: np.array(v) for k, v in columns.items()}


def _omega_max(result: dict[str, np.ndarray]) -> float:
    values = [float(x) for name, col in result.items() if name.startswith("omega") for cell in col
              for x in cell.split()]
    return max(abs(x) for x in values)


def test_fmpy_simulate_runs_the_default_experiment_to_its_stop_time_at_rest(any_fmu, config, tmp_path):
    done, result = _fmpy_simulate(any_fmu.path, tmp_path)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert float(result["time"][-1]) == config.task("ok-straight").duration
    assert not any(int(f) for f in result["fault"])
    # nothing connected: the path inputs' start values hold the hands where the start pose puts them
    assert _omega_max(result) < 1e-9


def test_fmpy_simulate_runs_the_experiment_configs_fmu_to_its_stop_time(tmp_path):
    cfg = load_config("pcvcc:experiment.toml")
    report = generate(cfg, tmp_path / "generated")
    fmu = export_fmu(report.out_dir, tmp_path / "experiment.fmu", name=cfg.name)
    done, result = _fmpy_simulate(fmu.path, tmp_path)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert float(result["time"][-1]) == cfg.task("ok-straight").duration
    assert not any(int(f) for f in result["fault"])


def _nan_script(tmp_path, stop: float) -> np.ndarray:
    """q[1] = NaN at t = 0.1 s (the start pose otherwise), seq counting the measurements."""
    n = int(round(stop / H)) + 1
    with open(tmp_path / "in.csv", "w") as fh:
        fh.write("time,q[1],seq\n")
        for k in range(n):
            fh.write(f"{float(k * H)!r},{math.nan if k == round(T_FAULT / H) else -0.5!r},{k + 1}\n")
    return read_csv(str(tmp_path / "in.csv"))


def test_fmpy_with_a_nan_at_0_1s_goes_on_with_the_robot_stopped_while_it_lasts(fmu_model, tmp_path):
    result = simulate_fmu(str(fmu_model.path), input=_nan_script(tmp_path, 0.3), output_interval=H, stop_time=0.3,
                          output=["fault", "omega[1]", "omega[3]"])
    assert result["time"][-1] == pytest.approx(0.3)
    # the row at t_{k+1} holds the outputs of doStep(t_k): the first stop is doStep(0.1)'s
    first = int(np.flatnonzero(result["fault"])[0])
    assert result["time"][first] == pytest.approx(T_FAULT + H)
    assert result["fault"][first] == 1 and result["omega[1]"][first] == 0.0 and result["omega[3]"][first] == 0.0
    assert result["fault"][-1] == 0   # finite again: healthy


def test_fmpy_with_on_fault_end_returns_the_results_up_to_the_fault(fmu_model, tmp_path):
    result = simulate_fmu(str(fmu_model.path), input=_nan_script(tmp_path, 0.3), output_interval=H, stop_time=0.3,
                          start_values={"on_fault": 1}, output=["fault", "omega[1]"])
    # fmpy read fmi2Terminated and fmi2LastSuccessfulTime after the fmi2Discard, sampled there, stopped
    assert result["time"][-1] == pytest.approx(T_FAULT, abs=1e-12)
    assert result["fault"][-1] == 1 and result["omega[1]"][-1] == 0.0 and not np.any(result["fault"][:-1])


@pytest.mark.parametrize("early", [True, False], ids=["early-return", "no-early-return"])
def test_fmi3_on_fault_end_asks_to_terminate_at_the_fault_returning_early_when_allowed(fmu3_model, early):
    with FmuSlave(fmu3_model.path, early_return=early) as slave:
        slave.start(0.0, {"on_fault": 1})
        slave.do_step(0.0, T_FAULT)
        assert not slave.ended and slave.reached == pytest.approx(T_FAULT)
        slave.set("q", [math.nan] + [0.0] * 16)
        slave.do_step(T_FAULT, 5 * H)
        assert slave.ended and slave.get("fault")[0] == 1
        assert slave.reached == pytest.approx(T_FAULT if early else T_FAULT + 5 * H, abs=1e-12)
        slave.terminate()


# --- libcosim (libcosimpy). Its engine ignores FMI 2.0 Enumeration variables (it warns "FMI 2.0
# Enumeration variable type not supported"), so task, solver and on_fault keep their defaults
# there; and libcosimpy 0.0.6 imports FMI 1.0 and 2.0 only.

@pytest.fixture(scope="module", autouse=False)
def libcosim():
    try:
        import libcosimpy  # noqa: F401
    except ImportError:
        pytest.fail("libcosimpy is not installed; it is a test extra: pip install -e '.[test]'")


def _execution(fmu_path):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=int(round(H * 1e9)))   # [ns]
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_path), instance_name="controller"))
    observer, manipulator = CosimObserver.create_last_value(), CosimManipulator.create_override()
    execution.add_observer(observer)
    execution.add_manipulator(manipulator)
    return execution, index, observer, manipulator


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def test_libcosim_runs_the_default_experiment_to_its_end(libcosim, fmu_model, config):
    from libcosimpy.CosimEnums import CosimExecutionState

    vr = {v.name: v.valueReference for v in read_model_description(str(fmu_model.path)).modelVariables}
    execution, index, observer, _ = _execution(fmu_model.path)
    stop = config.task("ok-straight").duration
    assert execution.simulate_until(target_time=_ns(stop))
    status = execution.status()
    assert status.current_time == _ns(stop) and status.state == CosimExecutionState.STOPPED.value
    assert observer.last_integer_values(index, [vr["fault"]]) == [0]
    assert max(abs(x) for x in observer.last_real_values(index, [vr[f"omega[{i + 1}]"] for i in range(14)])) < 1e-9


def test_libcosim_with_a_nan_at_0_1s_goes_on_with_omega_zero_without_an_error(libcosim, fmu_model):
    from libcosimpy.CosimEnums import CosimExecutionState, CosimVariableType

    vr = {v.name: v.valueReference for v in read_model_description(str(fmu_model.path)).modelVariables}
    omega = [vr[f"omega[{i + 1}]"] for i in range(14)]
    execution, index, observer, manipulator = _execution(fmu_model.path)
    assert execution.simulate_until(target_time=_ns(T_FAULT))
    manipulator.slave_real_values(index, [vr["q[1]"]], [math.nan])
    assert execution.step()                       # the doStep at t = 0.1 s sees the NaN: a warning, no error
    assert observer.last_integer_values(index, [vr["fault"]]) == [1]
    assert observer.last_real_values(index, omega) == [0.0] * 14
    manipulator.reset_variables(index, CosimVariableType.REAL, [vr["q[1]"]])
    assert execution.simulate_until(target_time=_ns(0.3))
    status = execution.status()
    assert status.current_time == _ns(0.3) and status.state == CosimExecutionState.STOPPED.value
    assert observer.last_integer_values(index, [vr["fault"]]) == [0]


def test_libcosim_and_fmpy_give_bit_identical_outputs_for_the_same_inputs(libcosim, fmu_model, config, robot,
                                                                           tmp_path):
    # the path inputs 5 mm off the hands, q[1] drifting: both masters set the same values at t_k = k h
    from pcvcc.tasks.robots import initial_configuration

    steps = 300
    vr = {v.name: v.valueReference for v in read_model_description(str(fmu_model.path)).modelVariables}
    q0 = initial_configuration(config, config.task("ok-straight").initial)
    r_p1 = float(np.asarray(robot.r(q0)).ravel()[0]) + 0.005
    q1 = [float(q0[0] + 1e-5 * k) for k in range(steps + 1)]
    with open(tmp_path / "in.csv", "w") as fh:
        fh.write("time,q[1]\n")
        fh.writelines(f"{float(k * H)!r},{q1[k]!r}\n" for k in range(steps + 1))
    names = [f"omega[{i + 1}]" for i in range(14)] + ["track_err"]
    result = simulate_fmu(str(fmu_model.path), input=read_csv(str(tmp_path / "in.csv")), output_interval=H,
                          stop_time=steps * H, start_values={"r_p[1]": r_p1}, output=names + ["fault"])
    by_fmpy = np.column_stack([result[n] for n in names + ["fault"]])[1:]   # row k + 1: doStep(t_k)'s outputs

    execution, index, observer, manipulator = _execution(fmu_model.path)
    assert execution.real_initial_value(index, vr["r_p[1]"], r_p1)
    rows = []
    for k in range(steps):
        manipulator.slave_real_values(index, [vr["q[1]"]], [q1[k]])
        assert execution.step()
        rows.append(observer.last_real_values(index, [vr[n] for n in names])
                    + observer.last_integer_values(index, [vr["fault"]]))
    by_libcosim = np.array(rows, dtype=float)
    assert np.max(np.abs(by_fmpy[:, :14])) > 0   # the robot is commanded to move
    np.testing.assert_array_equal(by_libcosim, by_fmpy)
