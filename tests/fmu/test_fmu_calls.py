"""Calls into the FMI 2.0 FMU, right and wrong: any step size and start time (the controller steps
at its sample instants), stopping faults that go on or end the run as the FMI 2.0 status
functions say, the stale check armed by seq, logging only in enabled categories, and wrong calls
that return an error status with a logged message and never crash the importer. They run in a
subprocess (fmu_calls.py), all scenarios in one: a crash would fail every test here and name the
scenario on stderr."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
H = 1e-3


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


def _categories(case: dict) -> list[str]:
    return [m.split(":", 2)[1] for m in case["messages"]]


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


def test_steps_of_half_one_and_a_half_and_sixteen_periods_are_accepted_and_bad_ones_change_nothing(calls):
    case = calls["any_step_size_is_accepted_and_bad_ones_change_nothing"]
    assert case["status"] == [OK, OK, OK] + [ERROR] * 5 + [OK]
    errors = _errors_with_messages(case, 5)
    assert all("communicationStepSize" in e and "must be positive and finite" in e for e in errors)
    assert case["values"]["time_after_steps"] == pytest.approx(0.018, abs=1e-15)
    assert case["values"]["time_after_refusals"] == case["values"]["time_after_steps"]


def test_output_hold_step_takes_whole_periods_from_an_instant_and_refuses_other_steps(calls):
    case = calls["output_hold_step_takes_whole_periods_from_an_instant"]
    assert case["status"] == [OK, ERROR, ERROR, OK]
    errors = _errors_with_messages(case, 2)
    assert all("output_hold = step needs a doStep of a whole number of periods" in e for e in errors)
    assert case["values"]["time_after_refusals"] == pytest.approx(0.010, abs=1e-15)
    assert case["values"]["time_at_end"] == pytest.approx(0.012, abs=1e-15)


def test_a_communication_point_that_is_not_the_fmus_time_is_refused(calls):
    case = calls["communication_point_is_not_the_fmus_time"]
    assert case["status"] == [ERROR, OK, ERROR]
    assert "is not the FMU's time 0.001 s" in _errors_with_messages(case, 2)[1]


@pytest.mark.parametrize("name, faults", [
    ("start_off_the_period_grid_steps_at_the_next_instant", [0, 1]),
    ("times_past_a_million_seconds_step_on_the_same_grid", [0, 1, 1]),
])
def test_off_grid_and_late_starts_step_at_the_next_sample_instant_t_k_h(calls, name, faults):
    # q is non-finite from the start: the fault appears at the doStep that holds the instant, not before
    case = calls[name]
    assert case["values"]["faults"] == faults
    assert case["status"] == [WARNING] + [OK if f == 0 else WARNING for f in faults[:2]] + [OK] * (len(faults) - 2)
    start = 1e6 + 0.0005 if "million" in name else 0.0005
    assert case["values"]["time"] == pytest.approx(start + 0.0005 * len(faults), abs=1e-9)
    assert f"at t = {start + 0.0005:.6f} s" in case["messages"][-1]


def test_a_start_time_that_is_not_finite_is_refused(calls):
    case = calls["start_time_not_finite"]
    assert case["status"] == ["instance", ERROR, OK]
    assert "startTime = nan" in _errors_with_messages(case, 1)[0]


def test_a_nan_input_stops_the_robot_with_a_warning_and_the_run_goes_on(calls):
    case = calls["nan_input_stops_the_robot_and_the_run_goes_on"]
    assert case["status"] == [WARNING, WARNING, OK, OK]
    warnings = [m for m in case["messages"] if m.startswith("1:logStatusWarning:")]
    assert warnings[0].startswith("1:logStatusWarning:fmi2SetReal: q[1] = nan is not finite")
    assert warnings[1].startswith("1:logStatusWarning:fmi2DoStep: fault code 1 (non-finite input) at t = 0.000000 s")
    assert "the run goes on (on_fault = continue)" in warnings[1]
    assert case["values"]["omega"] == [0.0] * 14 and case["values"]["fault"] == 1
    assert case["values"]["last_successful_time"] == pytest.approx(H)
    assert case["values"]["fault_after"] == 0


def test_with_on_fault_end_a_nan_ends_the_run_at_its_instant_as_fmi2_status_says(calls):
    case = calls["nan_input_ends_the_run_with_on_fault_end"]
    assert case["status"] == [OK, WARNING, DISCARD, ERROR, OK]   # ... and fmi2Terminate is allowed
    discard = next(m for m in case["messages"] if m.startswith("2:"))
    assert discard.startswith("2:logStatusDiscard:fmi2DoStep: fault code 1 (non-finite input) at t = 0.003000 s")
    v = case["values"]
    assert v["terminated"] is True and v["last_successful_time"] == pytest.approx(3 * H, abs=1e-15)
    assert v["omega"] == [0.0] * 14 and v["fault"] == 1
    assert "the FMU ended the run at a stopping fault" in _errors_with_messages(case, 1)[0]


def test_a_parameter_set_out_of_range_after_initialisation_is_refused_and_the_old_value_kept(calls):
    case = calls["infinite_parameter"]
    assert case["status"] == [ERROR, ERROR, OK]
    errors = _errors_with_messages(case, 2)
    assert "zeta" in errors[0] and "inf" in errors[0] and "zeta" in errors[1] and "-1" in errors[1]
    # the entry named once, its value, then what it allows, then what happens
    assert errors[0].count("zeta") == 1 and "= inf is refused: zeta" in errors[0], errors[0]
    assert "allowed" in errors[0] and errors[0].endswith("the previous value is kept"), errors[0]
    v = case["values"]
    # the next doStep runs with the old value: healthy, the robot moving along the task's path
    assert v["zeta_after"] == v["zeta_before"] > 0 and v["fault"] == 0 and any(x != 0.0 for x in v["omega"])


def test_rolling_back_after_an_ended_run_continues_healthy(calls):
    case = calls["rollback_after_an_ended_run_continues_healthy"]
    assert case["status"] == [OK, OK, WARNING, DISCARD, OK, OK, OK]
    v = case["values"]
    assert v["fault"] == 0 and not v["terminated"] and any(x != 0.0 for x in v["omega"])


def test_a_master_that_never_drives_seq_never_trips_the_stale_check(calls):
    case = calls["seq_left_alone_never_trips_stale"]
    assert case["status"] == [OK] * 60 and case["values"]["fault"] == 0


def test_a_seq_changed_once_arms_the_check_and_a_frozen_one_then_trips_stale_after_stale_periods(calls, config):
    case = calls["seq_changed_once_then_frozen_trips_stale_after_stale_periods"]
    n = config.stale_periods
    assert case["values"] == {"warning_at_do_step": n, "fault": 4}
    assert "the stale-sensor check is armed" in case["messages"][0]
    assert f"fault code 4 (stale sensor) at t = {n * 1e-3:.6f} s" in case["messages"][-1]


def test_an_armed_seq_frozen_over_one_long_step_trips_stale_inside_it(calls, config):
    case = calls["armed_seq_frozen_within_a_20_period_step"]
    assert config.stale_periods < 20
    assert case["status"] == [OK, WARNING]
    assert case["values"]["last_successful_time"] == pytest.approx(20 * H)
    assert case["values"]["fault"] == 4 and case["values"]["omega"] == [0.0] * 14
    assert f"at t = {config.stale_periods * H:.6f} s" in case["messages"][-1]


@pytest.mark.parametrize("name, expected", [
    ("logging_off_at_instantiation_logs_nothing_even_errors", []),
    ("logging_on_at_instantiation_logs_the_documented_set",
     ["logStatusWarning", "logEvents", "logStatusWarning", "logStatusError"]),
    ("set_debug_logging_with_log_events_logs_only_events", ["logEvents"]),
    ("set_debug_logging_off_silences_every_category", []),
])
def test_only_enabled_categories_log(calls, name, expected):
    # the same calls each time: a non-finite value, a doStep that stops the robot, a wrong call (FMI 2.0.3
    # 2.1.5: the logger is called only for categories enabled by SetDebugLogging or loggingOn)
    case = calls[name]
    assert case["status"][-3:] == [WARNING, WARNING, ERROR]
    assert _categories(case) == expected


def test_set_debug_logging_with_no_categories_switches_all_of_them_on(calls):
    cats = _categories(calls["set_debug_logging_with_no_categories_logs_all_of_them"])
    assert set(cats) == {"logCalls", "logStatusWarning", "logEvents", "logStatusError"}


def test_an_unknown_log_category_is_refused_and_known_ones_log_calls(calls):
    case = calls["unknown_log_category"]
    assert case["status"] == ["instance", ERROR, OK, OK]
    assert "unknown log category logEverything" in case["messages"][0]
    assert "0:logCalls:fmi2EnterInitializationMode (state instantiated)" in case["messages"]


def test_null_arrays_and_state_pointers_are_errors_with_messages_and_n_zero_needs_none(calls):
    case = calls["null_pointers"]
    assert case["status"] == [ERROR] * 14 + [OK] * 3
    errors = _errors_with_messages(case, 14)
    assert errors[0] == "fmi2GetReal: vr[] is NULL with n = 2"
    assert errors[1] == "fmi2GetReal: values[] is NULL with n = 2"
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


def test_unknown_value_references_wrong_types_outputs_and_fixed_parameters_are_refused_whole(calls, fmu_model):
    from fmpy import read_model_description

    vr = {v.name: v.valueReference for v in read_model_description(str(fmu_model.path)).modelVariables}
    case = calls["bad_value_references_types_and_outputs"]
    errors = _errors_with_messages(case, 10)
    assert f"omega[1] (value reference {vr['omega[1]']}) is an output, not settable" in errors[2]
    assert "s[1]" in errors[3] and "is internal" in errors[3]
    assert "task is a fixed parameter" in errors[5]
    assert f"seq (value reference {vr['seq']}) is of type Integer" in errors[8]
    assert "zeta" in errors[9] and "is of type Real" in errors[9]
    assert case["values"]["q1"] == -0.5  # the call that also named an output stored nothing


def test_out_of_range_enumerations_and_counts_are_refused_with_the_allowed_values(calls, config):
    case = calls["out_of_range_parameters_and_counts"]
    assert case["status"] == ["instance"] + [ERROR] * 5 + [OK] * 4
    errors = _errors_with_messages(case, 5)
    tasks = ", ".join(f"{i + 1} = {name}" for i, name in enumerate(config.tasks))
    assert errors[0] == f"fmi2SetInteger: task = 99 is not allowed (0 = inputs, {tasks})"
    assert errors[2] == "fmi2SetInteger: solver = 3 is not allowed (0 = auto, 1 = tracking, 2 = adjust)"
    assert errors[3] == "fmi2SetInteger: stale_periods = 0 is not allowed (1..1000000000)"
    assert errors[4] == f"fmi2SetInteger: ctl_delay = 99 is not allowed (0..{config.max_delay_periods})"
    assert case["values"]["stale_periods"] == 7


def test_functions_not_offered_say_so(calls):
    case = calls["not_offered_functions"]
    assert case["status"] == [ERROR, ERROR, ERROR, ERROR, DISCARD]
    assert all("not supported" in e for e in _errors_with_messages(case, 4))


def test_a_wrong_size_or_foreign_bytes_do_not_deserialize(calls):
    case = calls["bad_serialized_state"]
    assert case["status"] == [OK, OK, OK, ERROR, ERROR, ERROR, OK, OK, OK, OK]
    errors = _errors_with_messages(case, 3)
    assert "the bytes are not a serialized state of this FMU" in errors[1]
