"""The system as SSP: `pcvcc export-ssp` joins the controller and plant FMUs, and libcosim
(from_ssp_file, through the ssp backend) and fmpy (simulate_ssp) run it with no Python of ours
in the loop. 10 s of ok-straight on the ideal plant and on delay1-lag5-noise: the true state, the
command and r at every period equal the C harness's bit for bit (the same generated code and the
same world; the engines only move the values)."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from pcvcc.backends.c import run_c
from pcvcc.backends.setup import setup_task
from pcvcc.backends.ssp import run_ssp
from pcvcc.cli import main
from pcvcc.codegen.ssp_export import export_ssp

PLANTS = ["ideal", "delay1-lag5-noise"]


@pytest.fixture(scope="session")
def ssp_folder(tmp_path_factory):
    return tmp_path_factory.mktemp("ssp")


@pytest.fixture(scope="session", params=PLANTS)
def ssp_run(request, config, c_model, ssp_folder):
    """(setup, the .ssp, the C harness's log) of ok-straight on the plant."""
    setup = setup_task(config, "ok-straight", plant=request.param)
    ssp = export_ssp(config, c_model.generated_root / config.name, ssp_folder / f"{request.param}.ssp",
                     task="ok-straight", plant=request.param, fmu_dir=ssp_folder)
    harness = run_c(setup, generated_root=c_model.generated_root, build_root=c_model.build_root)
    return setup, ssp, harness


def _state_command_r(log, nq, steps):
    first = log.columns.index("x_sp")
    return log.data[:steps, first:first + nq], log.block("omega")[:steps], log.block("r")[:steps]


def test_the_ssp_holds_both_fmus_every_plants_parameters_and_the_experiment(ssp_run, config):
    setup, ssp, _ = ssp_run
    with zipfile.ZipFile(ssp) as zf:
        names = set(zf.namelist())
        ssd = zf.read("SystemStructure.ssd").decode()
    assert {"SystemStructure.ssd", "resources/controller.fmu", "resources/plant.fmu"} <= names
    assert {f"resources/{p}.ssv" for p in config.plants if config.plants[p].kind == "kinematic"} <= names
    assert ssd.count("<ssd:Connection ") == config.nq + 2 + config.n_omega   # q_meas, seq, age; omega
    assert 'endElement="controller" endConnector="seq"' in ssd and 'endConnector="age"' in ssd
    assert 'startTime="-0.0005"' in ssd and f'stopTime="{setup.task.duration:g}' in ssd
    assert 'baseStepSize="0.0005"' in ssd


def test_libcosim_runs_the_ssp_as_the_c_harness_bit_for_bit(ssp_run, config, c_model, ssp_folder):
    setup, ssp, harness = ssp_run
    log = run_ssp(setup, ssp=ssp, generated_root=c_model.generated_root, fmu_dir=ssp_folder)
    steps = setup.steps + 1
    assert log.data.shape == harness.data[:steps].shape
    for ours, theirs in zip(_state_command_r(log, config.nq, steps), _state_command_r(harness, config.nq, steps)):
        np.testing.assert_array_equal(ours, theirs)
    assert np.max(np.abs(log.block("omega"))) > 0.01   # the robot is driven


def test_fmpy_simulate_ssp_runs_the_ssp_as_the_c_harness_bit_for_bit(ssp_run, config, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv

    setup, ssp, harness = ssp_run
    h, steps = setup.h, setup.steps
    with zipfile.ZipFile(ssp) as zf:   # fmpy applies a parameter set it is given: the plant's, from the .ssp
        zf.extract(f"resources/{setup.plant.name}.ssv", tmp_path)
    values = read_ssv(str(tmp_path / "resources" / f"{setup.plant.name}.ssv"))
    res = simulate_ssp(str(ssp), start_time=-h / 2, stop_time=setup.task.duration, step_size=h / 2,
                       parameter_set=values)

    def block(component, name, count, rows):
        return np.column_stack([res[f"{component}.{name}[{i + 1}]"] for i in range(count)])[rows]

    # row j is after the step to -h/2 + (j + 1) h/2: even rows end at t_k (the plant's state), odd
    # rows after the controller's step at t_k (its command)
    ours = (block("plant", "q", config.nq, slice(0, 2 * steps, 2)),
            block("controller", "omega", config.n_omega, slice(1, 2 * steps, 2)),
            block("plant", "r", 6, slice(0, 2 * steps, 2)))
    for a, b in zip(ours, _state_command_r(harness, config.nq, steps)):
        np.testing.assert_array_equal(a, b)


def test_export_ssp_writes_the_file_and_refuses_an_unknown_plant_in_one_line(tmp_path, capsys, c_model):
    out = tmp_path / "system.ssp"
    assert main(["export-ssp", "ok-straight", "--plant", "no-such-plant", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pcvcc: error:") and "no-such-plant" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
