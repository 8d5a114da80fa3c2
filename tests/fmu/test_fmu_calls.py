"""Wrong calls into the FMU return an error status with a logged message and never crash the
importer. They run in a subprocess (fmu_calls.py), all scenarios in one: a crash would fail
every test here and name the scenario on stderr."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pcvcc.controller.params import ParamLayout

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3


@pytest.fixture(scope="module")
def calls(fmu_model) -> dict:
    script = Path(__file__).with_name("fmu_calls.py")
    done = subprocess.run([sys.executable, str(script), str(fmu_model.path)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, f"the importer process died (last scenario on stderr):\n{done.stderr[-2000:]}"
    return json.loads(done.stdout)


def _errors_with_messages(case: dict, n: int) -> list[str]:
    """The case's messages at status ERROR, checked to be one per refused call."""
    errors = [m.split(":", 2)[2] for m in case["messages"] if m.startswith(f"{ERROR}:logStatusError:")]
    assert case["status"].count(ERROR) == n == len(errors), case
    return errors


def test_do_step_before_initialisation_is_an_error_naming_the_state(calls):
    case = calls["do_step_before_initialisation"]
    assert case["status"] == ["instance", ERROR, OK, OK, ERROR]
    assert _errors_with_messages(case, 2) == ["fmi2DoStep: not allowed in state instantiated",
                                              "fmi2DoStep: not allowed in state initialization mode"]


def test_calls_out_of_sequence_are_errors_and_reset_starts_again(calls):
    case = calls["wrong_call_sequence"]
    assert case["status"] == ["instance", ERROR, ERROR, ERROR, OK, ERROR, ERROR, OK, OK, ERROR, OK, OK, OK, OK]
    errors = _errors_with_messages(case, 6)
    assert errors[0] == "fmi2Terminate: not allowed in state instantiated"
    assert errors[-1] == "fmi2DoStep: not allowed in state terminated"


def test_a_step_size_that_is_not_a_whole_number_of_periods_is_refused_and_changes_nothing(calls):
    case = calls["step_size_not_a_whole_number_of_periods"]
    assert case["status"] == [ERROR] * 7 + [OK]
    errors = _errors_with_messages(case, 7)
    assert "0.0015 s is not a whole number of periods h = 0.001 s" in errors[0]
    assert all("communicationStepSize" in e for e in errors)
    assert case["values"] == {"time_after_refusals": 0.0, "time_after_step": 0.01}


def test_a_communication_point_that_is_not_the_fmus_time_is_refused(calls):
    case = calls["communication_point_is_not_the_fmus_time"]
    assert case["status"] == [ERROR, OK, ERROR]
    assert "is not the FMU's time 0.001 s" in _errors_with_messages(case, 2)[1]


def test_a_start_time_off_the_period_grid_is_refused(calls):
    case = calls["start_time_off_the_period_grid"]
    assert case["status"] == ["instance", ERROR, ERROR, OK]
    assert "startTime = 0.0005" in _errors_with_messages(case, 2)[0]


def test_a_nan_input_is_accepted_with_a_warning_and_the_step_stops_the_robot_with_discard(calls):
    case = calls["nan_input"]
    assert case["status"] == [WARNING, DISCARD, ERROR]
    warning, discard, error = case["messages"]
    assert warning.startswith("1:logStatusWarning:fmi2SetReal: q[1] = nan is not finite")
    assert discard.startswith("2:logStatusDiscard:fmi2DoStep: fault code 1 (non-finite input)")
    assert "roll back with fmi2SetFMUstate" in error
    assert case["values"]["omega"] == [0.0] * 14 and case["values"]["fault"] == 1
    assert case["values"]["last_successful_time"] == 0.0


def test_an_infinite_parameter_stops_the_robot_too(calls):
    case = calls["infinite_parameter"]
    assert case["status"] == [WARNING, DISCARD] and case["values"]["fault"] == 1
    assert "zeta = inf is not finite" in case["messages"][0]


def test_rolling_back_after_a_discard_continues_healthy(calls):
    case = calls["rollback_after_a_discard"]
    assert case["status"] == [OK, OK, OK, WARNING, DISCARD, OK, OK, OK]
    assert case["values"]["fault"] == 0 and any(v != 0.0 for v in case["values"]["omega"])


def test_a_master_that_stops_advancing_seq_trips_stale_after_stale_periods(calls, config):
    case = calls["frozen_seq_trips_stale_after_stale_periods"]
    n = config.stale_periods
    assert case["values"] == {"discard_at_do_step": n, "fault": 4}
    assert f"fault code 4 (stale sensor) from t = {n * 1e-3:.6f} s" in case["messages"][-1]


def test_a_seq_frozen_over_one_long_communication_step_trips_stale_at_the_next(calls, config):
    case = calls["frozen_seq_within_a_20_period_step"]
    assert config.stale_periods < 20
    assert case["status"] == [OK, DISCARD]
    # the first doStep's measurement was fresh; at the second it is 20 periods old, past stale_periods
    assert case["values"]["last_successful_time"] == pytest.approx(20 * 1e-3)
    assert case["values"]["fault"] == 4 and case["values"]["omega"] == [0.0] * 14


def test_null_arrays_and_state_pointers_are_errors_with_messages_and_n_zero_needs_none(calls):
    case = calls["null_pointers"]
    assert case["status"] == [ERROR] * 14 + [OK] * 3
    errors = _errors_with_messages(case, 14)
    assert errors[0] == "fmi2GetReal: vr[] is NULL with n = 2"
    assert errors[1] == "fmi2GetReal: value[] is NULL with n = 2"
    assert "fmi2GetFMUstate: FMUstate is NULL" in errors


def test_a_null_instance_is_an_error_for_every_function(calls):
    assert calls["null_instance"]["status"] == [ERROR] * 8  # and fmi2FreeInstance(NULL) returned


@pytest.mark.parametrize("name, text", [
    ("wrong_guid", "GUID {00000000-0000-0000-0000-000000000000} does not match"),
    ("model_exchange_is_not_offered", "offers Co-Simulation only"),
    ("no_memory_callbacks", "allocateMemory and freeMemory are required"),
])
def test_instantiate_refuses_a_wrong_guid_type_or_callbacks_with_a_message(calls, name, text):
    case = calls[name]
    assert case["status"] == ["NULL"] and len(case["messages"]) == 1 and text in case["messages"][0]


def test_instantiate_refuses_a_missing_name_or_callbacks(calls):
    assert calls["null_or_empty_instance_name"]["status"] == ["NULL", "NULL"]
    assert all("instanceName is NULL or empty" in m for m in calls["null_or_empty_instance_name"]["messages"])
    assert calls["null_callbacks"]["status"] == ["NULL"]  # no logger to tell


def test_unknown_value_references_outputs_and_fixed_parameters_are_refused_whole(calls, config):
    case = calls["bad_value_references_and_outputs"]
    errors = _errors_with_messages(case, 8)
    omega_vr = config.nq + 12 + ParamLayout.for_arms(config.m).size   # after q, r_p, dr_p and p
    assert f"omega[1] (value reference {omega_vr}) is an output or internal, not settable" in errors[2]
    assert "task is a fixed parameter" in errors[5]
    assert case["values"]["q1"] == -0.5  # the call that also named an output stored nothing


def test_out_of_range_task_and_solver_are_refused_with_the_allowed_values(calls, config):
    case = calls["out_of_range_parameters"]
    assert case["status"] == ["instance", ERROR, ERROR, ERROR, OK]
    assert f"allowed: 0 for the r_p, dr_p inputs, 1..{len(config.tasks)}" in _errors_with_messages(case, 3)[0]


def test_an_unknown_log_category_is_refused_and_known_ones_log_calls(calls):
    case = calls["unknown_log_category"]
    assert case["status"] == ["instance", ERROR, OK, OK]
    assert "unknown log category logEverything" in case["messages"][0]
    assert "0:logCalls:fmi2EnterInitializationMode (state instantiated)" in case["messages"]


def test_functions_not_offered_say_so(calls):
    case = calls["not_offered_functions"]
    assert case["status"] == [ERROR, ERROR, ERROR, ERROR, DISCARD]
    assert all("not supported" in e for e in _errors_with_messages(case, 4))


def test_a_wrong_size_or_foreign_bytes_do_not_deserialize(calls):
    case = calls["bad_serialized_state"]
    assert case["status"] == [OK, OK, OK, ERROR, ERROR, ERROR, OK, OK, OK, OK]
    errors = _errors_with_messages(case, 3)
    assert "the bytes are not a serialized state of this FMU" in errors[1]
