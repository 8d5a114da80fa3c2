"""The plant FMU (firmware_sim/plant_fmu/): clean in fmpy's validation and fmu-manipulation-toolbox's
check for FMI 2.0 and 3.0; a NaN or out-of-range parameter is refused with a message, the old
value kept; driven with the C harness's commands it is the harness's plant to the bit."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from pcvcc.backends.c import run_c
from pcvcc.backends.setup import setup_task
from pcvcc.codegen.plant_fmu import export_plant_fmu

T = 2.0   # [s] of ok-straight driven open loop with the harness's commands


@pytest.fixture(scope="session")
def plant_fmus(c_model, config, tmp_path_factory):
    folder = tmp_path_factory.mktemp("plant-fmu")
    gen = c_model.generated_root / config.name
    return {fmi: export_plant_fmu(gen, folder / f"plant-fmi{fmi}.fmu", fmi=fmi) for fmi in (2, 3)}


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmpy_validates_the_plant_fmu(plant_fmus, fmi):
    assert validate_fmu(str(plant_fmus[fmi].path)) == []


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_manipulation_toolbox_finds_no_error_in_the_plant_fmu(plant_fmus, fmi):
    code = "import sys; from fmu_manipulation_toolbox.cli.fmutool import fmutool; sys.argv[0] = 'fmutool'; fmutool()"
    done = subprocess.run([sys.executable, "-c", code, "-input", str(plant_fmus[fmi].path), "-check"],
                          capture_output=True, text=True, timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0, text
    assert "No semantic error" in text and "seems to be compliant" in text, text


def _slave(path, messages):
    md = read_model_description(str(path))
    import shutil
    import tempfile
    from fmpy import extract

    unzip = extract(str(path), tempfile.mkdtemp(prefix="plant-fmu-"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="plant", fmiCallLogger=None)
    slave.instantiate(loggingOn=True, callbacks=None)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return slave, vr, lambda: shutil.rmtree(unzip, ignore_errors=True)


@pytest.mark.parametrize("name, value, words", [("jitter", float("nan"), "0 <= x < 1"),
                                                 ("slip", 1.0, "0 <= x < 1"),
                                                 ("lag[3]", -0.001, "0 <= x")])
def test_a_nan_or_out_of_range_real_parameter_is_an_error_and_the_old_value_stays(plant_fmus, name, value, words,
                                                                                 capfd):
    slave, vr, clean = _slave(plant_fmus[2].path, None)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal([vr[name]], [0.25 if name != "lag[3]" else 0.005])
        from fmpy.fmi1 import FMICallException
        with pytest.raises(FMICallException):
            slave.setReal([vr[name]], [value])
        assert slave.getReal([vr[name]]) == [0.25 if name != "lag[3]" else 0.005]
    finally:
        slave.freeInstance()
        clean()
    out = capfd.readouterr().out
    assert f"{name} = " in out and "is refused" in out and words in out and "previous value" in out, out


def test_an_out_of_range_integer_parameter_is_an_error_and_the_old_value_stays(plant_fmus, capfd):
    from fmpy.fmi1 import FMICallException

    slave, vr, clean = _slave(plant_fmus[2].path, None)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setInteger([vr["age_max"]], [1])
        with pytest.raises(FMICallException):
            slave.setInteger([vr["age_max"]], [99])
        assert slave.getInteger([vr["age_max"]]) == [1]
    finally:
        slave.freeInstance()
        clean()
    assert "age_max = 99 is refused (0 <= x <= 2)" in capfd.readouterr().out


@pytest.mark.parametrize("plant", ["ideal", "delay1-lag5-noise"])
def test_driven_with_the_harness_commands_the_plant_fmu_is_the_harness_plant_to_the_bit(
        config, c_model, plant_fmus, plant):
    # one plant code: the FMU steps the harness's world (pcvcc_world.c) with the parameters the SSP
    # export gives it, so the true state after each period is the harness's, bit for bit
    from pcvcc.codegen.contract import Resolved
    from pcvcc.codegen.ssp_export import plant_values

    setup = setup_task(config, "ok-straight", plant=plant)
    h, n = setup.h, config.n_omega
    steps = int(round(T / h))
    log = run_c(setup, steps=steps, generated_root=c_model.generated_root, build_root=c_model.build_root)
    resolved = Resolved.load(c_model.generated_root / config.name / f"{config.name}_resolved.json")
    entry = next(p for p in resolved.plants if p.name == plant)
    slave, vr, clean = _slave(plant_fmus[2].path, None)
    first = log.columns.index("x_sp")
    harness_q = log.data[:, first:first + config.nq]
    omega = log.block("omega")
    try:
        slave.setupExperiment(startTime=0.0)
        for name, kind, value in plant_values(resolved, config, entry, setup.q0):
            (slave.setInteger if kind == "Integer" else slave.setReal)([vr[name]], [value])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        q_vr = [vr[f"q[{i + 1}]"] for i in range(config.nq)]
        o_vr = [vr[f"omega[{i + 1}]"] for i in range(n)]
        rows = [slave.getReal(q_vr)]
        for k in range(steps):
            slave.setReal(o_vr, list(omega[k]))
            slave.doStep(k * h, h)
            rows.append(slave.getReal(q_vr))
    finally:
        slave.terminate()
        slave.freeInstance()
        clean()
    rows = np.array(rows)
    assert np.max(np.abs(rows[-1] - rows[0])) > 1e-3          # the robot moved
    np.testing.assert_array_equal(rows, harness_q[:steps + 1])
