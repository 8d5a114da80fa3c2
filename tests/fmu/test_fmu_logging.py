"""Logging per each standard, FMI 2.0 and 3.0, through fmpy: without loggingOn the FMU never calls
the logger; with it, FMI 2.0 starts with every category but logCalls and FMI 3.0 with all of them
(FMI 3.0 2.3.1); SetDebugLogging with categories leaves exactly those on in FMI 2.0 (2.1.5) and
adds them in FMI 3.0, whose way to log one category only is to switch all off first."""

from __future__ import annotations

import math

import pytest

from pcvcc.backends.fmu_slave import FmuSlave

ALL = {"logStatusWarning", "logStatusDiscard", "logStatusError", "logEvents", "logCalls"}


def _categories(fmu, logging_on: bool, calls: list[tuple[bool, list[str]]]) -> list[str]:
    """The categories logged by a NaN into q, the doStep that stops the robot, and a wrong call, after
    SetDebugLogging(on, categories) for each of `calls`."""
    seen: list[str] = []
    with FmuSlave(fmu.path, logger=lambda status, category, message: seen.append(category),
                  logging_on=logging_on) as slave:
        slave.start(0.0)
        for on, cats in calls:
            slave.set_debug_logging(on, cats)
        seen.clear()
        slave.set("q", [math.nan] + [0.0] * 16)
        slave.do_step(0.0, 1e-3)
        with pytest.raises(Exception):
            slave.do_step(0.5, 1e-3)   # not the FMU's time: an error
    return seen


def test_without_logging_on_the_logger_is_never_called(any_fmu):
    assert _categories(any_fmu, False, []) == []


def test_logging_on_starts_with_the_documented_set(any_fmu):
    logged = set(_categories(any_fmu, True, []))
    assert {"logStatusWarning", "logEvents", "logStatusError"} <= logged
    assert ("logCalls" in logged) == (any_fmu.fmi == 3)   # FMI 3.0: loggingOn enables every category


def test_set_debug_logging_of_log_events_logs_no_other_category(fmu_model):
    # the call: fmi2SetDebugLogging(fmi2True, 1, {"logEvents"})
    assert _categories(fmu_model, True, [(True, ["logEvents"])]) == ["logEvents"]


def test_fmi3_adds_categories_so_one_only_takes_switching_all_off_first(fmu3_model):
    assert set(_categories(fmu3_model, True, [(True, ["logEvents"])])) >= {"logEvents", "logCalls"}
    assert _categories(fmu3_model, True, [(False, []), (True, ["logEvents"])]) == ["logEvents"]


def test_set_debug_logging_off_for_one_category_keeps_the_others(any_fmu):
    logged = set(_categories(any_fmu, True, [(False, ["logStatusWarning"])]))
    assert "logStatusWarning" not in logged and {"logEvents", "logStatusError"} <= logged
