"""Calls into the FMI 2.0 FMU's binary, right and wrong, run by test_fmu_calls.py in a subprocess so
that a crash would take down only this process.

    python fmu_calls.py FMU_PATH

prints one JSON object: for each scenario, the status of each call (0 OK, 1 warning, 2 discard,
3 error; "NULL"/"instance" for fmi2Instantiate), the messages logged ("status:category:text"),
and values it read. The scenario's name goes to stderr before it runs, so a crash names it.
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from ctypes import POINTER, byref, c_char, c_size_t, cast
from typing import Any, Callable

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2Boolean, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CoSimulation,
                       fmi2FMUstate, fmi2Integer, fmi2LastSuccessfulTime, fmi2Real, fmi2String, fmi2Terminated,
                       fmi2ValueReference, defaultCallbacks)

H = 1e-3
END = 1   # on_fault = end


class Case:
    """One scenario: an instance of its own, its calls' statuses and the messages logged."""

    def __init__(self, slave: FMU2Slave, vr: dict[str, int], guid: str):
        self.slave, self.vr, self.guid = slave, vr, guid
        self.status: list[Any] = []
        self.messages: list[str] = []
        self.values: dict[str, Any] = {}
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self.callbacks.freeMemory = defaultCallbacks.freeMemory
        self.c = None

    def _log(self, env, name, status, category, message) -> None:
        self.messages.append(f"{status}:{(category or b'').decode()}:{(message or b'').decode()}")

    def call(self, name: str, *args) -> int:
        """Call fmi2<name>; record and return its status (fmpy raises above fmi2Warning)."""
        fn = getattr(self.slave, f"fmi2{name}")
        try:
            res = fn(*args)
        except FMICallException as exc:
            res = exc.status
        self.status.append(int(res) if res is not None else None)
        return self.status[-1]

    def instantiate(self, guid: str | None = None, kind: int = fmi2CoSimulation, name: bytes | None = b"case",
                    callbacks: Any = "own", logging_on: int = 1) -> bool:
        cb = byref(self.callbacks) if callbacks == "own" else callbacks
        self.c = self.slave.fmi2Instantiate(name, kind, (guid or self.guid).encode(), b"", cb, 0, logging_on)
        self.status.append("instance" if self.c else "NULL")
        return bool(self.c)

    def initialised(self, start: float = 0.0, logging_on: int = 1, **settings: int) -> None:
        """Instantiated, set up at `start`, `settings` (Integer / Enumeration name -> value) set in
        initialization mode; the statuses so far cleared."""
        assert self.instantiate(logging_on=logging_on)
        self.call("SetupExperiment", self.c, 0, 0.0, start, 0, 0.0)
        self.call("EnterInitializationMode", self.c)
        if settings:
            self.set_integer(list(settings), list(settings.values()))
        self.call("ExitInitializationMode", self.c)
        assert self.status[1:] == [0] * (len(self.status) - 1), self.status
        self.status.clear()

    def reals(self, names: list[str]):
        vrs = (fmi2ValueReference * len(names))(*[self.vr[n] for n in names])
        return vrs, (fmi2Real * len(names))()

    def set_real(self, names: list[str], values: list[float]) -> int:
        vrs, buf = self.reals(names)
        for i, v in enumerate(values):
            buf[i] = v
        return self.call("SetReal", self.c, vrs, len(names), buf)

    def get_real(self, names: list[str]) -> list[float]:
        vrs, buf = self.reals(names)
        self.call("GetReal", self.c, vrs, len(names), buf)
        self.status.pop()  # reads are not what the scenarios check
        return list(buf)

    def set_integer(self, names: list[str], values: list[int]) -> int:
        vrs = (fmi2ValueReference * len(names))(*[self.vr[n] for n in names])
        return self.call("SetInteger", self.c, vrs, len(names), (fmi2Integer * len(names))(*values))

    def get_integer(self, names: list[str]) -> list[int]:
        vrs = (fmi2ValueReference * len(names))(*[self.vr[n] for n in names])
        buf = (fmi2Integer * len(names))()
        self.call("GetInteger", self.c, vrs, len(names), buf)
        self.status.pop()
        return list(buf)

    def step(self, t: float, h: float = H) -> int:
        return self.call("DoStep", self.c, t, h, 1)

    def last_successful_time(self) -> float:
        value = fmi2Real()
        self.call("GetRealStatus", self.c, fmi2LastSuccessfulTime, byref(value))
        self.status.pop()
        return value.value

    def terminated(self) -> bool:
        value = fmi2Boolean()
        self.call("GetBooleanStatus", self.c, fmi2Terminated, byref(value))
        self.status.pop()
        return bool(value.value)

    def free(self) -> None:
        if self.c:
            self.slave.fmi2FreeInstance(self.c)
            self.c = None


OMEGA = [f"omega[{i + 1}]" for i in range(14)]
SCENARIOS: dict[str, Callable[[Case], None]] = {}


def scenario(fn: Callable[[Case], None]) -> Callable[[Case], None]:
    SCENARIOS[fn.__name__] = fn
    return fn


# --- calling sequence -----------------------------------------------------------------------


@scenario
def do_step_before_initialisation(k: Case) -> None:
    k.instantiate()
    k.step(0.0)
    k.call("SetupExperiment", k.c, 0, 0.0, 0.0, 0, 0.0)
    k.call("EnterInitializationMode", k.c)
    k.step(0.0)


@scenario
def wrong_call_sequence(k: Case) -> None:
    k.instantiate()
    k.call("Terminate", k.c)                     # not yet initialised
    k.call("ExitInitializationMode", k.c)        # not in initialization mode
    buf = (fmi2Real * 1)()
    k.call("GetReal", k.c, (fmi2ValueReference * 1)(0), 1, buf)  # FMI 2.0: not in "instantiated"
    k.call("EnterInitializationMode", k.c)
    k.call("EnterInitializationMode", k.c)       # twice
    k.call("SetupExperiment", k.c, 0, 0.0, 0.0, 0, 0.0)  # too late
    k.call("ExitInitializationMode", k.c)
    k.call("Terminate", k.c)
    k.step(0.0)                                  # after terminate
    k.call("Reset", k.c)                         # back to instantiated: starts again
    k.call("EnterInitializationMode", k.c)
    k.call("ExitInitializationMode", k.c)
    k.step(0.0)


# --- time: any step, any start ----------------------------------------------------------------


@scenario
def any_step_size_is_accepted_and_bad_ones_change_nothing(k: Case) -> None:
    k.initialised()
    t = 0.0
    for h in (0.5e-3, 1.5e-3, 16e-3):
        k.step(t, h)
        t += h
    k.values["time_after_steps"] = k.last_successful_time()
    for h in (0.0, -1e-3, math.nan, math.inf, 1e300):
        k.step(t, h)
    k.values["time_after_refusals"] = k.last_successful_time()
    k.step(t, 1e-3)                              # and it goes on from there


STEP = 1  # output_hold = step


@scenario
def output_hold_step_takes_whole_periods_from_an_instant(k: Case) -> None:
    k.initialised(output_hold=STEP)
    k.step(0.0, 10e-3)                           # 10 periods: one command for them
    k.values["omega_after_10ms"] = k.get_real(["omega[3]"])[0]
    k.step(10e-3, 1.5e-3)                        # not a whole number of periods
    k.step(10e-3, 0.5e-3)
    k.values["time_after_refusals"] = k.last_successful_time()
    k.step(10e-3, 2e-3)                          # and it goes on from there
    k.values["time_at_end"] = k.last_successful_time()


@scenario
def communication_point_is_not_the_fmus_time(k: Case) -> None:
    k.initialised()
    k.step(0.005)
    k.step(0.0)
    k.step(0.0)                                  # the FMU is at 1 ms now


def _instants_seen(k: Case, start: float, steps: list[float]) -> None:
    """q[1] non-finite from the start: the fault code appears at the first doStep holding a
    sample instant t = k h and not before."""
    k.set_real(["q[1]"], [math.nan])
    faults, t = [], start
    for h in steps:
        k.step(t, h)
        faults.append(k.get_integer(["fault"])[0])
        t += h
    k.values["faults"] = faults
    k.values["time"] = k.last_successful_time()


@scenario
def start_off_the_period_grid_steps_at_the_next_instant(k: Case) -> None:
    k.initialised(start=0.0005)
    _instants_seen(k, 0.0005, [0.0005, 0.0005])   # [0.5, 1) ms: no instant; [1, 1.5) ms: the instant 1 ms


@scenario
def times_past_a_million_seconds_step_on_the_same_grid(k: Case) -> None:
    k.initialised(start=1e6 + 0.0005)
    _instants_seen(k, 1e6 + 0.0005, [0.0005, 0.0005, 0.0005])


@scenario
def start_time_not_finite(k: Case) -> None:
    k.instantiate()
    k.call("SetupExperiment", k.c, 0, 0.0, math.nan, 0, 0.0)
    k.call("SetupExperiment", k.c, 0, 0.0, 0.0005, 0, 0.0)


# --- stopping faults ----------------------------------------------------------------------------


@scenario
def nan_input_stops_the_robot_and_the_run_goes_on(k: Case) -> None:
    k.initialised()
    k.set_real(["q[1]"], [math.nan])
    k.step(0.0)
    k.values["omega"] = k.get_real(OMEGA)
    k.values["fault"] = k.get_integer(["fault"])[0]
    k.values["last_successful_time"] = k.last_successful_time()
    k.set_real(["q[1]"], [-0.5])                 # finite again: the next instant is healthy
    k.step(H)
    k.values["fault_after"] = k.get_integer(["fault"])[0]


@scenario
def nan_input_ends_the_run_with_on_fault_end(k: Case) -> None:
    k.initialised(on_fault=END)
    k.step(0.0, 3 * H)                           # healthy
    k.set_real(["q[1]"], [math.nan])
    k.step(3 * H, 5 * H)                         # the fault at the instant 3 ms: the run ends there
    k.values["omega"] = k.get_real(OMEGA)
    k.values["fault"] = k.get_integer(["fault"])[0]
    k.values["terminated"] = k.terminated()
    k.values["last_successful_time"] = k.last_successful_time()
    k.step(3 * H)                                # the run has ended: refused
    k.call("Terminate", k.c)


@scenario
def infinite_parameter(k: Case) -> None:
    k.initialised(task=1)
    k.values["zeta_before"] = k.get_real(["zeta"])[0]
    k.set_real(["zeta"], [math.inf])             # refused on set: the previous value is kept
    k.set_real(["zeta"], [-1.0])
    k.step(0.0, 0.01)
    k.values["zeta_after"] = k.get_real(["zeta"])[0]
    k.values["fault"] = k.get_integer(["fault"])[0]
    k.values["omega"] = k.get_real(OMEGA)


@scenario
def rollback_after_an_ended_run_continues_healthy(k: Case) -> None:
    k.initialised(on_fault=END, task=1)
    k.step(0.0, 0.5)                             # half a second of the built-in path
    state = fmi2FMUstate()
    k.call("GetFMUstate", k.c, byref(state))
    k.set_real(["q[5]"], [-math.inf])
    k.step(0.5)
    k.call("SetFMUstate", k.c, state)            # back to before the bad value: q[5] as it was
    k.step(0.5)
    k.values["omega"] = k.get_real(OMEGA)
    k.values["fault"] = k.get_integer(["fault"])[0]
    k.values["terminated"] = k.terminated()
    k.call("FreeFMUstate", k.c, byref(state))


# --- the sensor check --------------------------------------------------------------------------


@scenario
def seq_left_alone_never_trips_stale(k: Case) -> None:
    k.initialised()
    for n in range(60):
        k.step(n * H)
    k.values["fault"] = k.get_integer(["fault"])[0]


@scenario
def seq_changed_once_then_frozen_trips_stale_after_stale_periods(k: Case) -> None:
    k.initialised()
    k.set_integer(["seq"], [1])                  # arms the check; then frozen
    n = 0
    while k.step(n * H) == 0 and n < 50:
        n += 1
    k.values["warning_at_do_step"] = n
    k.values["fault"] = k.get_integer(["fault"])[0]


@scenario
def armed_seq_frozen_within_a_20_period_step(k: Case) -> None:
    k.initialised()
    k.set_integer(["seq"], [1])
    k.step(0.0, 20 * H)                          # fresh at 0 ms, held after it: stale inside the step
    k.values["last_successful_time"] = k.last_successful_time()
    k.values["fault"] = k.get_integer(["fault"])[0]
    k.values["omega"] = k.get_real(OMEGA)


# --- logging --------------------------------------------------------------------------------------


def _a_fault_and_a_wrong_call(k: Case) -> None:
    """A warning (non-finite value), an event and a warning (the stop), an error (a wrong call)."""
    k.set_real(["q[1]"], [math.nan])
    k.step(0.0)
    k.step(0.5)                                  # not the FMU's time: an error


@scenario
def logging_off_at_instantiation_logs_nothing_even_errors(k: Case) -> None:
    k.initialised(logging_on=0)
    _a_fault_and_a_wrong_call(k)


@scenario
def logging_on_at_instantiation_logs_the_documented_set(k: Case) -> None:
    k.initialised(logging_on=1)
    _a_fault_and_a_wrong_call(k)


@scenario
def set_debug_logging_with_log_events_logs_only_events(k: Case) -> None:
    k.initialised(logging_on=1)
    k.call("SetDebugLogging", k.c, 1, 1, (fmi2String * 1)(b"logEvents"))
    _a_fault_and_a_wrong_call(k)


@scenario
def set_debug_logging_off_silences_every_category(k: Case) -> None:
    k.initialised(logging_on=1)
    k.call("SetDebugLogging", k.c, 0, 0, None)
    _a_fault_and_a_wrong_call(k)


@scenario
def set_debug_logging_with_no_categories_logs_all_of_them(k: Case) -> None:
    k.initialised(logging_on=0)
    k.call("SetDebugLogging", k.c, 1, 0, None)
    _a_fault_and_a_wrong_call(k)


@scenario
def unknown_log_category(k: Case) -> None:
    k.instantiate()
    cats = (fmi2String * 1)(b"logEverything")
    k.call("SetDebugLogging", k.c, 1, 1, cats)
    cats = (fmi2String * 2)(b"logEvents", b"logCalls")
    k.call("SetDebugLogging", k.c, 1, 2, cats)
    k.call("EnterInitializationMode", k.c)       # logCalls on: logged with status OK


# --- pointers, references, values -----------------------------------------------------------------


@scenario
def null_pointers(k: Case) -> None:
    k.initialised()
    vrs, buf = k.reals(["q[1]", "q[2]"])
    ivr, ibuf = (fmi2ValueReference * 1)(k.vr["seq"]), (fmi2Integer * 1)()
    k.call("GetReal", k.c, None, 2, buf)
    k.call("GetReal", k.c, vrs, 2, None)
    k.call("SetReal", k.c, None, 2, buf)
    k.call("SetReal", k.c, vrs, 2, None)
    k.call("GetInteger", k.c, None, 1, ibuf)
    k.call("SetInteger", k.c, ivr, 1, None)
    k.call("GetBoolean", k.c, None, 1, (fmi2Boolean * 1)())
    k.call("SetString", k.c, ivr, 1, None)
    k.call("GetFMUstate", k.c, None)
    k.call("SetFMUstate", k.c, None)
    k.call("FreeFMUstate", k.c, None)
    size = c_size_t()
    k.call("SerializedFMUstateSize", k.c, None, byref(size))
    k.call("GetRealStatus", k.c, fmi2LastSuccessfulTime, None)
    k.call("SetDebugLogging", k.c, 1, 1, None)
    k.values["refused"] = len(k.status)
    # n = 0 needs no arrays at all
    k.call("GetReal", k.c, None, 0, None)
    k.call("SetReal", k.c, None, 0, None)
    k.call("SetDebugLogging", k.c, 0, 0, None)


@scenario
def null_instance(k: Case) -> None:
    buf = (fmi2Real * 1)()
    k.call("DoStep", None, 0.0, H, 1)
    k.call("SetupExperiment", None, 0, 0.0, 0.0, 0, 0.0)
    k.call("EnterInitializationMode", None)
    k.call("GetReal", None, (fmi2ValueReference * 1)(0), 1, buf)
    k.call("SetReal", None, (fmi2ValueReference * 1)(0), 1, buf)
    k.call("GetFMUstate", None, byref(fmi2FMUstate()))
    k.call("Terminate", None)
    k.call("Reset", None)
    k.slave.fmi2FreeInstance(None)


@scenario
def wrong_guid(k: Case) -> None:
    k.instantiate(guid="{00000000-0000-0000-0000-000000000000}")


@scenario
def model_exchange_is_not_offered(k: Case) -> None:
    k.instantiate(kind=0)


@scenario
def null_or_empty_instance_name(k: Case) -> None:
    k.instantiate(name=None)
    k.instantiate(name=b"")


@scenario
def null_callbacks(k: Case) -> None:
    k.instantiate(callbacks=None)


@scenario
def no_memory_callbacks(k: Case) -> None:
    cb = fmi2CallbackFunctions()
    cb.logger = k.callbacks.logger
    k.instantiate(callbacks=byref(cb))


@scenario
def bad_value_references_types_and_outputs(k: Case) -> None:
    k.initialised()
    buf = (fmi2Real * 1)()
    k.call("GetReal", k.c, (fmi2ValueReference * 1)(9999), 1, buf)
    k.call("GetInteger", k.c, (fmi2ValueReference * 1)(9999), 1, (fmi2Integer * 1)())
    k.set_real(["q[1]", "omega[1]"], [0.25, 1.0])   # all or nothing: q[1] is not stored either
    k.values["q1"] = k.get_real(["q[1]"])[0]
    k.set_real(["s[1]"], [1.0])
    k.set_integer(["fault"], [0])
    k.set_integer(["task"], [0])                   # fixed parameter, in step mode
    k.call("GetBoolean", k.c, (fmi2ValueReference * 1)(0), 1, (fmi2Boolean * 1)())
    k.call("GetString", k.c, (fmi2ValueReference * 1)(0), 1, (fmi2String * 1)())
    k.call("GetReal", k.c, (fmi2ValueReference * 1)(k.vr["seq"]), 1, buf)          # an Integer read as Real
    k.call("SetInteger", k.c, (fmi2ValueReference * 1)(k.vr["zeta"]), 1, (fmi2Integer * 1)(1))


@scenario
def out_of_range_parameters_and_counts(k: Case) -> None:
    k.instantiate()
    k.set_integer(["task"], [99])
    k.set_integer(["task"], [-1])
    k.set_integer(["solver"], [3])
    k.set_integer(["stale_periods"], [0])
    k.set_integer(["ctl_delay"], [99])
    k.set_integer(["task"], [0])                   # fine before initialisation
    k.set_integer(["stale_periods"], [7])          # a count: an Integer, kept in p
    k.call("SetupExperiment", k.c, 0, 0.0, 0.0, 0, 0.0)
    k.call("EnterInitializationMode", k.c)
    k.values["stale_periods"] = k.get_integer(["stale_periods"])[0]


@scenario
def not_offered_functions(k: Case) -> None:
    k.initialised()
    k.call("GetDirectionalDerivative", k.c, None, 0, None, 0, None, None)
    k.call("SetRealInputDerivatives", k.c, None, 0, None, None)
    k.call("GetRealOutputDerivatives", k.c, None, 0, None, None)
    k.call("CancelStep", k.c)
    status = fmi2Integer()
    k.call("GetStatus", k.c, 0, byref(status))   # fmi2DoStepStatus: nothing pending, fmi2Discard


@scenario
def bad_serialized_state(k: Case) -> None:
    k.initialised()
    state = fmi2FMUstate()
    k.call("GetFMUstate", k.c, byref(state))
    size = c_size_t()
    k.call("SerializedFMUstateSize", k.c, state, byref(size))
    data = (c_char * size.value)()
    k.call("SerializeFMUstate", k.c, state, data, size.value)
    k.call("SerializeFMUstate", k.c, state, data, size.value - 1)
    garbage = (c_char * size.value)()
    other = fmi2FMUstate()
    k.call("DeSerializeFMUstate", k.c, garbage, size.value, byref(other))
    k.call("DeSerializeFMUstate", k.c, data, size.value - 8, byref(other))
    k.call("DeSerializeFMUstate", k.c, cast(data, POINTER(c_char)), size.value, byref(other))
    k.call("SetFMUstate", k.c, other)
    k.call("FreeFMUstate", k.c, byref(other))
    k.call("FreeFMUstate", k.c, byref(state))


def main(path: str) -> None:
    md = read_model_description(path)
    unzipdir = extract(path, unzipdir=tempfile.mkdtemp(prefix="pcvcc-fmu-calls-"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    out = {}
    for name, fn in SCENARIOS.items():
        print(name, file=sys.stderr, flush=True)
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=name)
        case = Case(slave, vr, md.guid)
        fn(case)
        case.free()
        out[name] = dict(status=case.status, messages=case.messages, values=case.values)
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
