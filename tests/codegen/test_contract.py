"""The typed contract between generation and its renderers and readers (codegen/contract.py): the
committed JSON reads back through its types and writes back byte for byte, the templates render
the committed headers from it, and a missing, renamed or mistyped field fails where it is
produced, naming it."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from pcvcc.codegen import contract, generate, header
from pcvcc.codegen.contract import ContractError, Resolved

COMMITTED = Path(__file__).resolve().parents[2] / "generated" / "sim"
JSON = COMMITTED / "sim_resolved.json"


@pytest.fixture(scope="module")
def committed() -> Resolved:
    return Resolved.load(JSON)


def test_the_committed_json_reads_back_through_the_types_and_writes_back_byte_for_byte(committed):
    assert isinstance(committed.tasks[0], contract.Task) and isinstance(committed.tasks[0].q0, tuple)
    assert isinstance(committed.roles["step"].inputs[0], contract.Port)
    assert committed.to_json() == JSON.read_text()


def test_the_templates_render_the_committed_headers_from_the_contract(committed):
    first = committed.generated
    rendered = {"sim_interface.h": header.render_interface_header(committed, first),
                "sim_simulation.h": header.render_simulation_header(committed, first),
                header.MODEL_HEADER: header.render_entry_header(committed, first, "model"),
                header.SIM_HEADER: header.render_entry_header(committed, first, "sim")}
    for name, text in rendered.items():
        assert text == (COMMITTED / name).read_text(), name


def test_a_role_reads_back_in_its_order_not_the_jsons_sorted_one(committed):
    # JSON sorts keys; the tracking step comes first and the paths in task order all the same
    assert list(committed.roles["step"].functions) == list(committed.solvers) == ["tracking", "adjust"]
    assert list(committed.roles["path"].functions) == [t.name for t in committed.tasks]
    assert list(committed.roles) == [*committed.firmware_roles, *committed.simulation_roles]


def _renamed_in_json(old: str, new: str) -> str:
    data = json.loads(JSON.read_text())
    data["tasks"][1][new] = data["tasks"][1].pop(old)
    return json.dumps(data)


def test_a_renamed_key_in_the_json_fails_reading_naming_the_field_and_where():
    with pytest.raises(ContractError) as err:
        Resolved.from_json(_renamed_in_json("path_function", "path_fn"), "sim_resolved.json")
    text = str(err.value)
    assert "sim_resolved.json.tasks[1] (Task)" in text and "no field 'path_function'" in text
    assert "unknown field 'path_fn'" in text


def test_a_missing_record_field_fails_reading_naming_it():
    data = json.loads(JSON.read_text())
    del data["model"]["period_s"]
    with pytest.raises(ContractError, match=r"resolved\.model \(Model\): no field 'period_s'"):
        Resolved.from_dict(data, "resolved")


def test_the_config_reads_back_typed_and_a_missing_or_extra_key_fails_in_one_line_naming_it(committed):
    assert isinstance(committed.config, contract.ResolvedConfig) and committed.config.left.urdf == "pcvcc:sawyer6.urdf"
    assert committed.config.m == committed.model.m and committed.config.fmu_task_start is None
    data = json.loads(JSON.read_text())
    data["config"]["rate"] = data["config"].pop("rate_hz")
    with pytest.raises(ContractError) as err:
        Resolved.from_dict(data, "sim_resolved.json")
    text = str(err.value)
    assert "\n" not in text and "sim_resolved.json.config (ResolvedConfig): no field 'rate_hz'; unknown field 'rate'" in text
    data["config"]["rate_hz"] = data["config"].pop("rate")
    del data["config"]["left"]["urdf_sha256"]
    with pytest.raises(ContractError, match=r"config\.left \(ConfigArm\): no field 'urdf_sha256'"):
        Resolved.from_dict(data, "sim_resolved.json")


def test_the_resolved_config_holds_every_field_of_the_config_but_its_source():
    # a field added to the config's schema must be added to ResolvedConfig (generation fails naming it)
    from pcvcc.config.schema import Config
    from pcvcc.model.urdf import Arm

    resolved = {f.name for f in dataclasses.fields(contract.ResolvedConfig)}
    assert resolved == {f.name for f in dataclasses.fields(Config)} - {"source"} | {"fmu_task_start"}
    assert {f.name for f in dataclasses.fields(contract.ConfigArm)} == {f.name for f in dataclasses.fields(Arm)} | {
        "urdf_sha256"}


def test_a_record_made_without_a_field_or_with_an_unknown_one_names_it(committed):
    fields = {f.name: getattr(committed.model, f.name) for f in dataclasses.fields(contract.Model)}
    with pytest.raises(ContractError, match=r"^Model: no field 'period_s'"):
        contract.Model(**{k: v for k, v in fields.items() if k != "period_s"})
    with pytest.raises(ContractError, match=r"^Model: unknown field 'period'"):
        contract.Model(**fields, period=1e-3)


def test_a_value_of_another_type_fails_where_the_record_is_made(committed):
    task = committed.tasks[0]
    with pytest.raises(ContractError, match=r"Task\.q0 is a list, not a tuple"):
        dataclasses.replace(task, q0=list(task.q0))
    with pytest.raises(ContractError, match=r"Task\.steps is 10\.5 \(float\), not int"):
        dataclasses.replace(task, steps=10.5)
    with pytest.raises(ContractError, match=r"Task\.params\['pcvcc'\]\[0\] is 'x'"):
        dataclasses.replace(task, params=dict(task.params, pcvcc=("x",)))


def test_a_field_renamed_in_the_contract_fails_generation_naming_it(config, monkeypatch):
    """Task.path_function renamed to path in the contract: generation, which still produces
    path_function, fails where it makes the task table, naming the field."""
    fields = [("path" if f.name == "path_function" else f.name, f.type) for f in dataclasses.fields(contract.Task)]
    renamed = dataclasses.make_dataclass("Task", fields, bases=(contract.Record,), frozen=True)
    monkeypatch.setattr(contract, "Task", renamed)
    with pytest.raises(ContractError, match=r"^Task: unknown field 'path_function'; no field 'path' \(allowed: "):
        generate.render(config)
