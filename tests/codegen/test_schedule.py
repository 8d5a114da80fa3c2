"""Our emitter (pcvcc.codegen.schedule) against CasADi's C, bit for bit: random SX graphs with
every operation it writes, and the generated step on the recorded ok-straight states."""

from __future__ import annotations

import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from pcvcc.codegen import emit, flags, functions, schedule
from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.errors import BuildError
from pcvcc.mcu import records

SEED = 27
UNARY = sorted(schedule._UNARY)
BINARY = sorted(schedule._BINARY)


def _random_graph(rng: np.random.Generator, n_nodes: int) -> ca.Function:
    """An SX Function of `n_nodes` random operations on 8 inputs, 4 "parameters" and constants,
    operands drawn mostly from recent values (deep chains) and sometimes from any (shared ones)."""
    x, p = ca.SX.sym("x", 8), ca.SX.sym("p", 4)
    values = [x[i] for i in range(8)] + [p[i] for i in range(4)] + [ca.SX(c) for c in (0.5, -2.0, 1e-3, 3.0)]
    ops = [(op, 1) for op in UNARY] + [(op, 2) for op in BINARY]
    for k in range(n_nodes):
        op, arity = ops[k % len(ops)] if k < 2 * len(ops) else ops[rng.integers(len(ops))]
        pick = lambda: values[-1 - rng.integers(min(12, len(values)))] if rng.random() < 0.7 \
            else values[rng.integers(len(values))]  # noqa: E731
        if op == ca.OP_CONSTPOW:  # a power with a constant exponent
            values.append(ca.constpow(pick(), ca.SX(float(rng.choice([2.5, -1.5, 3.0])))))
        else:
            values.append(ca.SX.unary(op, pick()) if arity == 1 else ca.SX.binary(op, pick(), pick()))
    outs = ca.vertcat(*values[12::3])
    return ca.Function("g", [x, p], [outs, ca.vertcat(*values[-5:])], ["x", "p"], ["y", "z"], {"cse": True})


# GCC's jump threading copies the path on which an `(a?b:0)` is 0 and then folds a libm call on
# that path's constants at full precision (MPFR), 1 ulp from glibc's result; which paths it copies
# depends on the statements' order. That is the compiler's, for CasADi's order as for ours (seed
# 30's graph differs in one entry without this flag, in none with it or at -O1): the random graphs,
# whose libm calls take if-else results everywhere, are compiled without it; the generated step is
# compared with the firmware's flags exactly (below).
RANDOM_GRAPH_EXTRA = ("-fno-thread-jumps",)


def _library(c_text: str, h_text: str, stem: str, folder: Path, extra: tuple[str, ...] = ()) -> Path:
    """`c_text` compiled as a shared library with the firmware's flags (firmware_sim/flags.mk)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{stem}.c").write_text(c_text)
    (folder / f"{stem}.h").write_text(h_text)
    lib = folder / f"lib{stem}.so"
    cmd = ["gcc", *flags.warnings(), *flags.optimisation(), *flags.generated_extra(), *extra, "-fPIC", "-shared",
           str(folder / f"{stem}.c"), "-o", str(lib), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return lib


def _both(fns: list[ca.Function], stem: str, folder: Path, extra: tuple[str, ...] = ()) -> tuple[Path, Path]:
    """Libraries of `fns` from CasADi's C and from ours (the same file but the bodies)."""
    libs = []
    for tag, scheduled in (("casadi", []), ("ours", [f.name() for f in fns])):
        c_text, h_text = emit.casadi_c(fns, stem, prefix=stem, connected=True, scheduled=scheduled)
        libs.append(_library(c_text, h_text, stem, folder / tag, extra))
    return libs[0], libs[1]


def _same_bits(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per entry: the same bits, or both NaN (the compiler may order a commutative operation's
    operands either way, which picks which NaN's payload survives)."""
    return (a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))


def test_every_operation_of_the_emitter_is_tested_and_unknown_ones_are_refused():
    f = _random_graph(np.random.default_rng(SEED), 400)
    used = {f.instruction_id(k) for k in range(f.n_instructions())}
    assert set(UNARY) | set(BINARY) <= used
    x = ca.SX.sym("x")
    with pytest.raises(BuildError, match="not written by the emitter"):
        schedule.body(ca.Function("bad", [x], [ca.erfinv(x)]))


@pytest.mark.parametrize("seed", range(4))
def test_random_graphs_are_bit_identical_to_casadis_c(tmp_path, seed):
    rng = np.random.default_rng(SEED + seed)
    f = _random_graph(rng, 600)
    casadi_lib, our_lib = _both([f], f"rand{seed}", tmp_path, RANDOM_GRAPH_EXTRA)
    theirs = CompiledFunction(load_library(casadi_lib), "g")
    ours = CompiledFunction(load_library(our_lib), "g")
    special = np.array([0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, -1e300, np.inf, -np.inf, np.nan, 3.0, np.pi])
    compared = 0
    for k in range(300):
        x = rng.normal(0, 2, 8) if k % 3 else rng.choice(special, 8)
        p = rng.uniform(-1, 1, 4)
        for a, b in zip(theirs(x, p), ours(x, p)):
            assert _same_bits(a, b).all(), (k, np.flatnonzero(~_same_bits(a, b))[:5])
            compared += a.size
    assert compared > 300 * 100


def test_the_schedule_computes_each_value_after_its_operands_and_frees_registers():
    nodes = schedule.graph(_random_graph(np.random.default_rng(SEED), 500))
    order = schedule.list_schedule(nodes)
    position = {i: k for k, i in enumerate(order)}
    assert sorted(order) == [i for i, n in enumerate(nodes) if not n.leaf]
    assert all(position[u] < position[i] for i in order for u in nodes[i].operands if not nodes[u].leaf)


@pytest.fixture(scope="module")
def steps(config):
    return functions.model_roles(config)["step"].functions


def test_the_generated_step_is_bit_identical_to_casadis_c_on_the_recorded_states(config, steps, tmp_path):
    # the 201 recorded ok-straight states of `pcvcc mcu` (every 50th period), both solvers' steps
    states = records.record_states(config)
    fns = list(steps.values())
    casadi_lib, our_lib = _both(fns, "sim_controller", tmp_path)
    theirs, ours = load_library(casadi_lib), load_library(our_lib)
    compared = 0
    for f in fns:
        a_fn, b_fn = CompiledFunction(theirs, f.name()), CompiledFunction(ours, f.name())
        for k in range(states.n):
            args = [states.inputs[name][k] for name in f.name_in()]
            for a, b in zip(a_fn(*args), b_fn(*args)):
                assert (a.view(np.uint64) == b.view(np.uint64)).all(), (f.name(), k)
                compared += a.size
    assert compared == len(fns) * states.n * sum(f.nnz_out(i) for i in range(f.n_out()))
