"""The FMU's files: fmpy's validation, modelDescription.xml from the resolved JSON alone (same
inputs, same bytes; starts from the task table), sources/ complete, only fmi2* exported."""

from __future__ import annotations

import copy
import json
import subprocess
import zipfile

from fmpy import read_model_description
from fmpy.validation import validate_fmu

from pcvcc.codegen import fmu_xml
from pcvcc.codegen.fmu import export_fmu
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.tasks.robots import initial_configuration


def _resolved(c_model, config) -> dict:
    return json.loads((c_model.generated_root / config.name / f"{config.name}_resolved.json").read_text())


def test_fmpy_validation_finds_no_problem(fmu_model):
    assert validate_fmu(str(fmu_model.path)) == []


def test_model_description_is_rendered_byte_identical_and_is_the_one_in_the_fmu(c_model, config, fmu_model):
    resolved = _resolved(c_model, config)
    first = fmu_xml.render_model_description(resolved)
    assert fmu_xml.render_model_description(copy.deepcopy(resolved)) == first
    with zipfile.ZipFile(fmu_model.path) as zf:
        assert zf.read("modelDescription.xml").decode() == first
        assert zf.read("sources/pcvcc_fmu_config.h").decode() == fmu_xml.render_fmu_header(resolved)
    assert fmu_model.guid in first and "generationDateAndTime" not in first


def test_a_second_export_of_the_same_inputs_gives_the_same_bytes(c_model, config, fmu_model, tmp_path):
    again = export_fmu(c_model.generated_root / config.name, tmp_path / "again.fmu", name=config.name,
                       build_dir=tmp_path / "stage")
    assert again.rebuilt and again.guid == fmu_model.guid
    assert again.path.read_bytes() == fmu_model.path.read_bytes()
    up_to_date = export_fmu(c_model.generated_root / config.name, tmp_path / "again.fmu", name=config.name,
                            build_dir=tmp_path / "stage")
    assert not up_to_date.rebuilt


def test_guid_is_a_hash_of_the_resolved_data(c_model, config):
    resolved = _resolved(c_model, config)
    changed = copy.deepcopy(resolved)
    changed["tasks"][0]["params"]["pcvcc"][0] += 1.0
    assert fmu_xml.fmu_guid(resolved) == fmu_xml.fmu_guid(copy.deepcopy(resolved))
    assert fmu_xml.fmu_guid(changed) != fmu_xml.fmu_guid(resolved)


def test_variables_are_structured_with_units_and_the_default_tasks_start_values(fmu_model, config):
    md = read_model_description(str(fmu_model.path))
    by_name = {v.name: v for v in md.modelVariables}
    task = config.task("ok-straight")
    q0 = initial_configuration(config, task.initial)
    p0 = task_parameters(config, task)
    nq, n = len(q0), config.n_omega
    assert [float(by_name[f"q[{i + 1}]"].start) for i in range(nq)] == list(q0)
    names = ParamLayout.for_arms(config.m).scalar_names()
    assert [float(by_name[name].start) for name in names] == list(p0)
    assert all(by_name[name].causality == "parameter" and by_name[name].variability == "tunable" for name in names)
    assert by_name["theta_lp[1]"].unit == "rad" and by_name["zeta"].unit == "1/s" and by_name["q[1]"].unit == "m"
    assert all(by_name[f"omega[{i + 1}]"].causality == "output" for i in range(n))
    assert by_name["omega[3]"].unit == "rad/s" and by_name["track_err"].unit == "m"
    assert by_name["fault"].type == "Integer" and by_name["seq"].type == "Integer"
    assert by_name["seq"].causality == "input" and by_name["task"].variability == "fixed"
    assert int(by_name["task"].start) == 1 + list(config.tasks).index("ok-straight")
    assert all(v.description for v in md.modelVariables)
    outputs = {u.variable.name for u in md.outputs}
    assert outputs == {f"omega[{i + 1}]" for i in range(n)} | {f"active[{i + 1}]" for i in range(n)} | {
        "track_err", "fault"}
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.modelIdentifier == fmu_model.model_identifier
    assert float(md.defaultExperiment.stepSize) == 1.0 / config.rate_hz


def test_sources_hold_every_listed_file_and_the_headers_but_no_fmi_headers(fmu_model):
    md = read_model_description(str(fmu_model.path))
    listed = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    with zipfile.ZipFile(fmu_model.path) as zf:
        names = set(zf.namelist())
    # the generated controller and paths, the runtime the harness uses too, and the wrapper
    assert listed == ["sim_controller.c", "sim_paths.c", "pcvcc_runtime.c", "fmu2.c"]
    assert {f"sources/{f}" for f in listed} <= names
    assert {"sources/sim_config.h", "sources/sim_controller.h", "sources/sim_paths.h", "sources/pcvcc_model.h",
            "sources/pcvcc_runtime.h", "sources/pcvcc_fmu_config.h"} <= names
    assert not any("fmi2Functions" in n for n in names)
    assert f"binaries/linux64/{fmu_model.model_identifier}.so" in names


def test_the_binary_exports_only_fmi2_functions(fmu_model, tmp_path):
    with zipfile.ZipFile(fmu_model.path) as zf:
        zf.extractall(tmp_path)
    so = tmp_path / "binaries" / "linux64" / f"{fmu_model.model_identifier}.so"
    done = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    symbols = [line.split()[-1] for line in done.stdout.splitlines() if line.split()[1] in ("T", "D", "B", "R")]
    assert symbols and all(s.startswith("fmi2") for s in symbols), symbols
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetFMUstate", "fmi2SerializeFMUstate"} <= set(symbols)
