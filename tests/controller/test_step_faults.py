"""Property tests of the compiled controller step's fault handling (hypothesis): whatever the
inputs a caller gives it each period, the outputs and the next memory are finite and omega stays
in its bounds, and the fault code says exactly when an input was not finite or K was near
singular. The parameters are checked when they are set and the memory is the step's own, so
neither is poisoned here (tests/controller/test_param_check.py checks the checks)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.controller import linalg
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.controller.faults import FAULT_INPUT, FAULT_SINGULAR, FAULT_STALE
from pcvcc.controller.ports import MEMORY_PORTS, STEP_IN, step_call
from pcvcc.tasks.robots import initial_configuration

NONFINITE = (np.nan, np.inf, -np.inf)
GIVEN = [p.name for p in STEP_IN if p.name != "p" and p.name not in MEMORY_PORTS]   # checked each period
# physically arbitrary: up to a million in SI units (inputs near 1e300 overflow inside the maths
# and raise FAULT_OVERFLOW instead, tested separately)
FINITE = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@pytest.fixture(scope="module")
def compiled(c_model):
    return CompiledFunction(load_library(c_model.build.library), "sim_step_tracking")


def _by_name(f, **inputs):
    """Call the compiled step by input name (defaults as pcvcc.controller.ports gives them)."""
    args = []
    for port, size in zip(STEP_IN, f.sizes_in):
        if port.name in inputs:
            args.append(np.atleast_1d(np.asarray(inputs[port.name], dtype=float)))
        else:   # a default is a scalar for every entry of its port
            args.append(np.full(size, float(port.default)))
    return f(*args)


@pytest.fixture(scope="module")
def step(compiled):
    return lambda **inputs: _by_name(compiled, **inputs)


def _floored_pivots(A: np.ndarray, floor: float, order: list[int]) -> np.ndarray:
    """The raw pivots of the step's LDL' of A, its rows taken in `order`, with each pivot raised
    to `floor` as it goes (pcvcc.controller.linalg.ldl): below the floor means near singular."""
    A = A[np.ix_(order, order)]
    n = A.shape[0]
    L, U, raw = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    for j in range(n):
        dj = A[j, j] - L[j, :j] @ U[j, :j]
        raw[j] = dj
        dj = max(dj, floor)
        for i in range(j + 1, n):
            U[i, j] = A[i, j] - L[i, :j] @ U[j, :j]
            L[i, j] = U[i, j] / dj
    return raw


def _pivot_order(robot) -> list[int]:
    """The order the step factorises KK' in: the minimum-degree order of its structure (the
    hands' z rows, coupled to their own arm only, first)."""
    q = ca.SX.sym("q", robot.nq)
    order = linalg.fill_reducing_order(linalg.gram(robot.K(q)))
    assert order == [2, 5, 0, 1, 3, 4]
    return order


@pytest.fixture(scope="module")
def layout(config):
    return ParamLayout.for_arms(config.m)


def _memory(config, last_seq: float = 0.0) -> np.ndarray:
    """The step's memory at the start (zeros), having last seen sequence counter `last_seq`."""
    memory = memory_layout(config.m, config.max_delay_periods)
    mem = np.zeros(memory.size)
    mem[memory.field("last_seq").offset] = last_seq
    return mem


def _case(data, config, layout, *, near_task: bool):
    """Inputs of one call: realistic around a task's start, or wild but finite."""
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q0 = initial_configuration(config, task.initial)
    if near_task:
        q = q0 + np.array(data.draw(st.lists(st.floats(-0.5, 0.5), min_size=q0.size, max_size=q0.size)))
        vec = lambda n, lim: np.array(data.draw(st.lists(st.floats(-lim, lim), min_size=n, max_size=n)))  # noqa: E731
        s, r_p, dr_p, ddr_p = vec(6, 1.0), vec(6, 2.0), vec(6, 1.0), vec(6, 1.0)
        t = data.draw(st.floats(0.0, 20.0))
    else:
        vec = lambda n: np.array(data.draw(st.lists(FINITE, min_size=n, max_size=n)))  # noqa: E731
        q, s, r_p, dr_p, ddr_p = vec(q0.size), vec(6), vec(6), vec(6), vec(6)
        t = data.draw(FINITE)
    # the floor spans the configurations' pivots so that both verdicts occur
    p[layout.field("kkt_floor").offset] = data.draw(st.floats(1e-6, 2.0))
    return dict(t=np.array([t]), q=q, s=s, r_p=r_p, dr_p=dr_p, ddr_p=ddr_p, p=p)


def _poison(data, inputs):
    """Maybe put NaN/inf into some entries of the inputs a caller gives; returns whether it did."""
    if not data.draw(st.booleans()):
        return False
    for _ in range(data.draw(st.integers(1, 3))):
        name = data.draw(st.sampled_from(sorted(k for k in inputs if k in GIVEN)))
        i = data.draw(st.integers(0, inputs[name].size - 1))
        inputs[name][i] = data.draw(st.sampled_from(NONFINITE))
    return True


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_outputs_are_finite_bounded_and_the_fault_code_is_exact(data, step, config, robot, layout):
    inputs = _case(data, config, layout, near_task=data.draw(st.booleans()))
    poisoned = _poison(data, inputs)
    p = inputs["p"]
    lo = p[layout.field("omega_min").offset:][:config.n_omega]
    hi = p[layout.field("omega_max").offset:][:config.n_omega]
    mem = _memory(config, last_seq=6.0)   # seq 7: a fresh measurement
    omega, s_next, mem_next, fault, track_err, active, r, s_l = step(seq=7.0, mem=mem, **inputs)
    for name, v in dict(omega=omega, s_next=s_next, mem_next=mem_next, track_err=track_err, active=active,
                        r=r, s_l=s_l).items():
        assert np.all(np.isfinite(v)), f"{name} not finite: {v}"
    assert np.all(omega >= lo) and np.all(omega <= hi)
    code = int(fault[0])
    if poisoned:
        event("non-finite input")
        assert code == FAULT_INPUT, code
        assert np.all(omega == 0.0)
        np.testing.assert_array_equal(s_next, inputs["s"])   # s kept while stopped
        return
    K = np.asarray(robot.K(inputs["q"]))
    floor = p[layout.field("kkt_floor").offset]
    pivots = _floored_pivots(K @ K.T, floor, _pivot_order(robot))
    assume(np.all(np.abs(pivots - floor) > 1e-9 * max(1.0, floor)))   # no verdict to the last bit
    singular = bool(np.any(pivots < floor))
    event("near singular" if singular else "regular")
    assert code == (FAULT_SINGULAR if singular else 0), (code, pivots, floor)
    # a pivot below the floor means an eigenvalue below it (pivots of an SPD matrix are >= its smallest)
    assert not singular or np.linalg.eigvalsh(K @ K.T).min() < floor


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), exponent=st.integers(150, 307))
def test_inputs_near_overflow_still_give_finite_bounded_outputs(data, exponent, step, config, layout):
    inputs = _case(data, config, layout, near_task=True)
    name = data.draw(st.sampled_from(["q", "s", "r_p", "dr_p", "ddr_p", "t"]))
    inputs[name][data.draw(st.integers(0, inputs[name].size - 1))] = data.draw(st.sampled_from([-1, 1])) * 10.0 ** exponent
    out = step(seq=7.0, mem=_memory(config, last_seq=6.0), **inputs)
    assert all(np.all(np.isfinite(v)) for v in out)
    assert np.all(np.abs(out[0]) <= 1.5)
    if name != "s":   # a given input beyond INPUT_LIMIT is no reading: the robot stops
        assert int(out[3][0]) & FAULT_INPUT and np.all(out[0] == 0)


def test_a_sensor_that_stops_advancing_stops_the_robot_after_stale_periods(step, config):
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    r_p = np.asarray(step(t=0.0, q=q, s=np.zeros(6), r_p=np.zeros(6), dr_p=np.zeros(6), p=p, seq=1.0,
                          mem=_memory(config))[6])
    mem, s = _memory(config), np.zeros(6)
    faults = []
    for k in range(30):
        seq = float(min(k, 4) + 1)              # 1..5 fresh, then frozen at 5
        omega, s, mem, fault = step(t=k * 1e-3, q=q, s=s, r_p=r_p, dr_p=np.zeros(6), p=p, seq=seq, mem=mem)[:4]
        faults.append(int(fault[0]))
        if fault[0]:
            assert np.all(omega == 0.0)
    # seq stops at period 4: periods 5.. repeat it; the 10th repeat (period 14) trips the fault
    assert faults[:14] == [0] * 14 and all(f == FAULT_STALE for f in faults[14:])
    # a fresh measurement clears it at once; the command ramps back from the stop
    omega, s, mem, fault = step(t=0.03, q=q, s=s, r_p=r_p + 1e-3, dr_p=np.zeros(6), p=p, seq=99.0, mem=mem)[:4]
    assert fault[0] == 0 and np.any(omega != 0.0)
    assert np.max(np.abs(omega)) <= config.monitors.recovery_step * (1 + 1e-12)


def test_the_compiled_step_equals_casadis_on_a_non_finite_entry_of_any_input(compiled, config, layout):
    """NaN, +inf and -inf into each entry of each input a caller gives each period, in turn, at a
    running state (memory from a few periods of ok-straight): the C and CasADi's evaluation agree
    on every output bit. The C's min/max differ from C99's fmin/fmax only when the first operand
    is NaN (codegen/emit.py), so this is what shows that such a value never reaches an output."""
    from pcvcc.controller.step import config_step
    from pcvcc.tasks.robots import robot_for

    f = config_step(config, robot_for(config), "tracking")
    task = config.task("ok-straight")
    p = task_parameters(config, task)
    q = initial_configuration(config, task.initial)
    s, mem = np.zeros(6), _memory(config)
    r_p = step_call(f, t=0.0, q=q, s=s, r_p=np.zeros(6), dr_p=np.zeros(6), p=p, seq=1.0, mem=mem)["r"]
    dr_p = np.full(6, 0.05)
    for k in range(3):   # a running state: the estimator's, lag model's and monitors' memory filled
        out = step_call(f, t=k * 1e-3, q=q, s=s, r_p=r_p, dr_p=dr_p, p=p, seq=float(k + 1), mem=mem)
        s, mem = out["s_next"], out["mem_next"]
    base = dict(t=np.array([3e-3]), q=q, age=np.array([-1.0]), seq=np.array([4.0]), r_p=r_p, dr_p=dr_p,
                ddr_p=np.full(6, 0.1), p=p, hold=np.array([1.0]), s=s, mem=mem)
    assert list(base) == [p_.name for p_ in STEP_IN]
    cases = 0
    for name in GIVEN:
        for i in range(base[name].size):
            for bad in NONFINITE:
                args = {k: v.copy() for k, v in base.items()}
                args[name][i] = bad
                want = [np.asarray(v).ravel() for v in f(*args.values())]
                got = compiled(*args.values())
                for j, (a, b) in enumerate(zip(got, want)):
                    np.testing.assert_array_equal(a, b, err_msg=f"{name}[{i}] = {bad}: output {f.name_out(j)}")
                cases += 1
    assert cases == 3 * sum(base[name].size for name in GIVEN)
