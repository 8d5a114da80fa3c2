"""The FMUs' files, FMI 2.0 and 3.0: fmpy's validation, modelDescription.xml from the resolved JSON
alone (same inputs, same bytes; starts from the task table), what the XML declares (types,
counts, descriptions, dependencies, flags, GUID), documentation/, sources/ complete, only fmi2* or
fmi3* exported, and an export that leaves nothing but the .fmu."""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
import uuid
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from pcvcc.cli import main
from pcvcc.codegen import fmu_doc, fmu_header, fmu_layout, fmu_xml
from pcvcc.codegen.contract import Resolved
from pcvcc.codegen.fmu_export import export_fmu, fmi_headers_dir
from pcvcc.controller.params import COUNTS, ParamLayout, task_parameters
from pcvcc.controller.faults import FAULT_BITS, FAULT_WORDS, STOPPING_FAULTS
from pcvcc.tasks.robots import initial_configuration


def _resolved(c_model, config) -> Resolved:
    return Resolved.load(c_model.generated_root / config.name / f"{config.name}_resolved.json")


def _md(fmu):
    return read_model_description(str(fmu.path))


def test_fmpy_validation_finds_no_problem(any_fmu):
    assert validate_fmu(str(any_fmu.path)) == []


def _toolbox_check(fmu_path) -> subprocess.CompletedProcess:
    """fmu-manipulation-toolbox's `fmutool -check`: its generic conformity and semantic checks of
    modelDescription.xml, a checker written independently of fmpy's; it exits non-zero on an error."""
    pytest.importorskip("fmu_manipulation_toolbox", reason="pip install fmu-manipulation-toolbox (a test extra)")
    code = "import sys; from fmu_manipulation_toolbox.cli.fmutool import fmutool; sys.argv[0] = 'fmutool'; fmutool()"
    return subprocess.run([sys.executable, "-c", code, "-input", str(fmu_path), "-check"],
                          capture_output=True, text=True, timeout=120)


def test_fmu_manipulation_toolbox_checks_find_no_error(any_fmu):
    done = _toolbox_check(any_fmu.path)
    text = done.stdout + done.stderr
    assert done.returncode == 0, text
    assert "No semantic error" in text and "seems to be compliant" in text, text


def test_fmu_manipulation_toolbox_check_fails_on_a_broken_description(fmu_model, tmp_path):
    """The check above can fail: the same FMU with two variables of one name."""
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(fmu_model.path) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                xml = data.decode()
                names = re.findall(r'<ScalarVariable name="([^"]+)"', xml)
                xml = xml.replace(f'name="{names[1]}"', f'name="{names[0]}"', 1)
                data = xml.encode()
            dst.writestr(item, data)
    done = _toolbox_check(broken)
    text = done.stdout + done.stderr
    assert done.returncode != 0 and "error(s) found" in text and "Traceback" not in text, text


def test_model_description_header_and_documentation_are_rendered_byte_identical_and_are_the_fmus(
        c_model, config, any_fmu):
    resolved = _resolved(c_model, config)
    fmi = any_fmu.fmi
    first = fmu_xml.render_model_description(resolved, fmi)
    assert fmu_xml.render_model_description(_resolved(c_model, config), fmi) == first
    with zipfile.ZipFile(any_fmu.path) as zf:
        assert zf.read("modelDescription.xml").decode() == first
        assert zf.read("sources/pcvcc_fmu_config.h").decode() == fmu_header.render_fmu_header(resolved, fmi)
        assert zf.read("documentation/index.html").decode() == fmu_doc.render_documentation(resolved, fmi)
    assert any_fmu.guid in first and "generationDateAndTime" not in first and f'fmiVersion="{fmi}.0"' in first


def test_a_second_export_of_the_same_inputs_gives_the_same_bytes_and_an_up_to_date_one_is_kept(
        c_model, config, any_fmu, tmp_path):
    gen = c_model.generated_root / config.name
    again = export_fmu(gen, tmp_path / "again.fmu", name=config.name, fmi=any_fmu.fmi)
    assert again.rebuilt and again.guid == any_fmu.guid
    assert again.path.read_bytes() == any_fmu.path.read_bytes()
    assert not export_fmu(gen, tmp_path / "again.fmu", name=config.name, fmi=any_fmu.fmi).rebuilt
    # the export staged nothing beside the .fmu (a temporary folder, a rename onto the target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again.fmu"]


def test_pcvcc_fmu_leaves_only_the_fmu_in_its_folder_and_says_which_version(tmp_path, capsys):
    out = tmp_path / "out" / "controller.fmu"
    assert main(["fmu", "--fmi", "3", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.parent.iterdir()) == ["controller.fmu"]
    assert "(FMI 3.0, written" in capsys.readouterr().out
    assert read_model_description(str(out)).fmiVersion == "3.0"


def test_an_fmi_version_not_offered_is_one_line_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["fmu", "--fmi", "1"])
    assert exc.value.code == 2 and "invalid choice: 1" in capsys.readouterr().err


def test_guid_is_an_rfc_4122_uuid_hashed_from_the_resolved_data(c_model, config):
    resolved = _resolved(c_model, config)
    for fmi in (2, 3):
        guid = fmu_layout.fmu_guid(resolved, fmi)
        parsed = uuid.UUID(guid.strip("{}"))
        assert guid == "{" + str(parsed) + "}" and parsed.version == 5 and parsed.variant == uuid.RFC_4122
        assert fmu_layout.fmu_guid(_resolved(c_model, config), fmi) == guid
        task = resolved.tasks[0]
        params = dict(task.params, pcvcc=(task.params["pcvcc"][0] + 1.0, *task.params["pcvcc"][1:]))
        changed = dataclasses.replace(resolved, tasks=(dataclasses.replace(task, params=params), *resolved.tasks[1:]))
        assert fmu_layout.fmu_guid(changed, fmi) != guid
    assert fmu_layout.fmu_guid(resolved, 2) != fmu_layout.fmu_guid(resolved, 3)


def test_start_values_are_the_default_tasks_and_the_path_inputs_hold_the_hands_at_the_start(any_fmu, config, robot):
    md = _md(any_fmu)
    by_name = {v.name: v for v in md.modelVariables}
    task = config.task("ok-straight")
    q0 = initial_configuration(config, task.initial)
    p0 = task_parameters(config, task)
    r0 = np.asarray(robot.r(q0)).ravel()

    def starts(name: str, n: int) -> list[float]:
        if any_fmu.fmi == 3 or n == 1:
            return [float(x) for x in str(by_name[name].start).split()]
        return [float(by_name[f"{name}[{i + 1}]"].start) for i in range(n)]

    assert starts("q", len(q0)) == list(q0)
    assert starts("r_p", 6) == list(r0) and starts("dr_p", 6) == [0.0] * 6
    for f in ParamLayout.for_arms(config.m).fields:
        assert starts(f.name, f.size) == list(p0[f.offset:f.offset + f.size]), f.name
    assert int(by_name["task"].start) == 0 and int(by_name["seq"].start) == 0
    assert float(md.defaultExperiment.stopTime) == task.duration
    assert float(md.defaultExperiment.stepSize) == 1.0 / config.rate_hz


def test_task_solver_on_fault_and_output_hold_are_enumerations_and_counts_are_integers(any_fmu, config):
    md = _md(any_fmu)
    by_name = {v.name: v for v in md.modelVariables}
    types = {t.name: [(i.name, int(i.value)) for i in t.items] for t in md.typeDefinitions}
    assert types["Task"] == [("inputs", 0)] + [(name, i + 1) for i, name in enumerate(config.tasks)]
    assert types["Solver"] == [("auto", 0), ("tracking", 1), ("adjust", 2)]
    assert types["OnFault"] == [("continue", 0), ("end", 1)]
    assert types["OutputHold"] == [("instant", 0), ("step", 1), ("point", 2)]
    for name, kind in (("task", "Task"), ("solver", "Solver"), ("on_fault", "OnFault"), ("output_hold", "OutputHold")):
        v = by_name[name]
        assert v.type == "Enumeration" and v.declaredType.name == kind and v.variability == "fixed", name
    integer = "Integer" if any_fmu.fmi == 2 else "Int32"
    for name in COUNTS:
        assert by_name[name].type == integer and by_name[name].causality == "parameter", name
    assert int(by_name["stale_periods"].min) == 1 and int(by_name["ctl_delay"].max) == config.max_delay_periods
    assert by_name["seq"].type == integer and by_name["fault"].type == integer


def test_every_description_is_distinct_and_says_what_it_is(any_fmu, config):
    md = _md(any_fmu)
    descriptions = [v.description for v in md.modelVariables]
    assert all(descriptions) and len(set(descriptions)) == len(descriptions)
    by_name = {v.name: v for v in md.modelVariables}
    low, high = ("theta_min[1]", "theta_max[1]") if any_fmu.fmi == 2 else ("theta_min", "theta_max")
    assert by_name[low].description.startswith("lower") and by_name[high].description.startswith("upper")
    fault = by_name["fault"].description
    for name, bit in FAULT_BITS.items():  # each bit named in words, and the stopping ones listed
        assert f"{bit} {FAULT_WORDS[name]}" in fault
    stopping = ", ".join(str(b) for b in sorted(FAULT_BITS.values()) if b & STOPPING_FAULTS)
    assert f"any of {stopping} is set" in fault and "bits 125" not in fault
    assert "r_p and dr_p are then unused" in by_name["task"].description
    assert "arms the check" in by_name["seq"].description


def test_no_output_depends_directly_on_an_input(any_fmu, config):
    md = _md(any_fmu)
    n = config.n_omega
    names = {u.variable.name for u in md.outputs}
    if any_fmu.fmi == 2:
        assert names == {f"omega[{i + 1}]" for i in range(n)} | {f"active[{i + 1}]" for i in range(n)} | {
            "track_err", "fault"}
    else:
        assert names == {"omega", "active", "track_err", "fault"}
    assert all(u.dependencies == [] for u in md.outputs)
    assert {u.variable.name for u in md.initialUnknowns} == names
    assert all(u.dependencies == [] for u in md.initialUnknowns)


def test_fmi3_keeps_vectors_as_arrays_and_has_its_independent_variable(fmu3_model, config):
    by_name = {v.name: v for v in _md(fmu3_model).modelVariables}
    for name, n in (("q", config.nq), ("r_p", 6), ("dr_p", 6), ("omega", config.n_omega), ("active", config.n_omega),
                    ("s", 6), ("theta_min", 2 * config.m)):
        assert [int(d.start) for d in by_name[name].dimensions] == [n], name
    assert by_name["omega"].unit == "rad/s" and by_name["r_p"].unit == "m" and by_name["q"].unit is None
    assert by_name["time"].causality == "independent" and by_name["time"].type == "Float64"


def test_capability_flags_say_what_the_fmu_does(any_fmu, config):
    cs = _md(any_fmu).coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canInterpolateInputs and not cs.canRunAsynchronuously
    if any_fmu.fmi == 3:   # it steps at fixed instants, has no Event Mode, and may return early (on_fault = end)
        assert float(cs.fixedInternalStepSize) == 1.0 / config.rate_hz
        assert not cs.hasEventMode and cs.mightReturnEarlyFromDoStep and not cs.providesIntermediateUpdate
    assert cs.maxOutputDerivativeOrder == 0 and not cs.canBeInstantiatedOnlyOncePerProcess
    assert cs.modelIdentifier == any_fmu.model_identifier


def test_documentation_names_every_variable_with_its_unit_and_how_to_drive_the_fmu(any_fmu):
    md = _md(any_fmu)
    with zipfile.ZipFile(any_fmu.path) as zf:
        html = zf.read("documentation/index.html").decode()
    for v in md.modelVariables:
        assert f"<code>{v.name}" in html, v.name
    assert "<td>rad/s</td>" in html and "<td>m</td>" in html
    for text in ("A sampled controller", "The sensor check", "on_fault = end", "Only enabled categories log",
                 "output_hold = step"):
        assert text in html


def test_sources_hold_every_listed_file_and_the_headers_but_no_fmi_headers(any_fmu):
    with zipfile.ZipFile(any_fmu.path) as zf:
        names = set(zf.namelist())
        if any_fmu.fmi == 2:
            listed = _md(any_fmu).buildConfigurations[0].sourceFileSets[0].sourceFiles
        else:
            build = zf.read("sources/buildDescription.xml").decode()
            listed = re.findall(r'<SourceFile name="([^"]+)"/>', build)
    wrapper = "fmu2.c" if any_fmu.fmi == 2 else "fmu3.c"
    # the generated controller and paths, the runtime and the task table the harness uses too, the
    # FMU core, the wrapper
    assert listed == ["sim_controller.c", "sim_paths.c", "pcvcc_runtime.c", "pcvcc_tasks.c", "pcvcc_fmu.c", "fmu_common.c", wrapper]
    assert {f"sources/{f}" for f in listed} <= names
    # the firmware's interface and the simulation's header both, but no longer one header holding both
    assert {"sources/sim_interface.h", "sources/sim_simulation.h", "sources/sim_controller.h",
            "sources/sim_paths.h", "sources/pcvcc_model.h", "sources/pcvcc_sim.h", "sources/pcvcc_runtime.h",
            "sources/pcvcc_tasks.h", "sources/pcvcc_fmu.h", "sources/pcvcc_fmu_config.h"} <= names
    assert "sources/sim_config.h" not in names
    assert not any("fmi2Functions" in n or "fmi3Functions" in n for n in names)
    platform = "linux64" if any_fmu.fmi == 2 else "x86_64-linux"
    assert f"binaries/{platform}/{any_fmu.model_identifier}.so" in names


def _exported_symbols(fmu, tmp_path) -> list[str]:
    with zipfile.ZipFile(fmu.path) as zf:
        zf.extractall(tmp_path)
    so = next(tmp_path.glob(f"binaries/*/{fmu.model_identifier}.so"))
    done = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    return [line.split()[-1] for line in done.stdout.splitlines() if line.split()[1] in ("T", "D", "B", "R")]


def test_the_fmi2_binary_exports_only_fmi2_functions(fmu_model, tmp_path):
    symbols = _exported_symbols(fmu_model, tmp_path)
    assert symbols and all(s.startswith("fmi2") for s in symbols), symbols
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetFMUstate", "fmi2SerializeFMUstate"} <= set(symbols)


def test_the_fmi3_binary_exports_every_function_of_fmi3functions_h_and_nothing_else(fmu3_model, tmp_path):
    declared = set(re.findall(r"FMI3_Export\s+fmi3\w+TYPE\s+(fmi3\w+);",
                              (fmi_headers_dir(3) / "fmi3Functions.h").read_text()))
    assert len(declared) > 70
    assert set(_exported_symbols(fmu3_model, tmp_path)) == declared


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_documentation_says_ranges_without_the_checks_internal_bound(c_model, config, fmi):
    """The check's outer bound (params.BIG = 1e9) keeps the step's products finite; it is no limit
    of the robot's, and the texts said stale_periods took 1 .. 1e+09."""
    resolved = _resolved(c_model, config)
    doc = fmu_doc.render_documentation(resolved, fmi)
    texts = [v.description for v in fmu_layout.fmu_variables(resolved, fmi)]
    assert not [t for t in texts if re.search(r"1e\+0?9|1000000000\b", t)]
    stale = next(v for v in fmu_layout.fmu_variables(resolved, fmi) if v.name == "stale_periods")
    assert stale.description.endswith("(a whole number of periods, 1 or more)") and stale.min == 1
    assert "allowed 0 or more" in doc and "allowed any value" in doc and "allowed (0, 1]" in doc
    assert not re.search(r"allowed [^,]*1e\+09", doc)
