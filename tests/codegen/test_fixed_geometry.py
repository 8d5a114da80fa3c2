"""The fixed-geometry build (`pcvcc generate --fixed-geometry`): the robot's entries of p folded
into the steps (codegen/fold.py, pcvcc/controller/robot_entries.py). Its steps equal the generic
ones on the recorded states (CasADi's evaluation and the compiled C), the fold is exact in float
too (random graphs, compiled), and its parameter check refuses any other value for a folded
entry, in Python and in C (the harness)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from pcvcc.cli import main
from pcvcc.codegen import emit, flags, fold, functions
from pcvcc.codegen.build import build, locked
from pcvcc.codegen.generate import generate
from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.config.starts import runnable_config
from pcvcc.controller.param_check import refused_entries
from pcvcc.controller.params import ParamLayout
from pcvcc.controller.robot_entries import FixedEntryRefused, fixed_check_function, fixed_entries, robot_fields
from pcvcc.mcu import records


@pytest.fixture(scope="module")
def fixed(config):
    return fixed_entries(runnable_config(config))


@pytest.fixture(scope="module")
def states(config):
    # the 201 recorded ok-straight states of `pcvcc mcu` (every 50th period); their step is the generic one
    return records.record_states(config)


@pytest.fixture(scope="module")
def fixed_model(config, shared_root):
    """The default config's fixed-geometry build, generated and built once (model sim_fixed)."""
    root = shared_root / "fixed-model"
    with locked(root):
        report = generate(config, root / "generated", fixed_geometry=True)
        result = build(report.out_dir, root / "build" / report.out_dir.name, name=report.out_dir.name)
    return report, result


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.astype(np.float64).tobytes() == b.astype(np.float64).tobytes()


def test_the_folded_fields_are_the_robots_and_every_task_gives_them_one_value(config, fixed):
    layout = ParamLayout.for_arms(config.m)
    fields = robot_fields(layout)
    assert {"theta_min", "theta_max", "omega_min", "omega_max", "gain_x", "lag_decay", "accel_limit"} <= set(fields)
    assert not {"zeta", "sigma", "alpha", "lambda1", "b", "x_p", "theta_lp", "track_lost_m", "ramp_step"} & set(fields)
    assert len(fixed.indices) == sum(layout.field(n).size for n in fields) < layout.size


def test_the_fold_knows_every_operation_the_emitter_writes():
    from pcvcc.codegen import schedule
    assert set(schedule._BINARY) <= fold._BINARY_OPS and set(schedule._UNARY) <= fold._UNARY_OPS


def test_the_folded_step_equals_the_generic_step_on_the_recorded_states(fixed, states):
    generic = states.setup.step
    folded = fold.fold(generic, "p", fixed.by_index, "double", "folded")
    assert functions.operation_count(folded) < functions.operation_count(generic)
    compared = 0
    for k in range(states.n):
        args = [states.inputs[name][k] for name in generic.name_in()]
        for a, b in zip(generic.call(args), folded.call(args)):
            assert _same_bits(np.asarray(a), np.asarray(b)), k
            compared += a.numel()
    assert compared == states.n * sum(generic.nnz_out(i) for i in range(generic.n_out()))


def test_on_bad_inputs_the_folded_step_faults_as_the_generic_one(fixed, states):
    # NaN, infinities and 1e308 in every entry of every input the world gives (not p, not the
    # memory: a memory the step did not write is refused by the memory check, and there a folded
    # 0 can multiply a non-finite entry away where the generic step raises its overflow fault)
    generic = states.setup.step
    folded = fold.fold(generic, "p", fixed.by_index, "double", "folded")
    memory = set(records.memory_ports(generic))
    base = [states.inputs[name][states.n // 2] for name in generic.name_in()]
    cases = 0
    for i, name in enumerate(generic.name_in()):
        if name == "p" or name in memory:
            continue
        for j in range(generic.nnz_in(i)):
            for bad in (np.nan, np.inf, -np.inf, 1e308):
                args = [np.array(a, dtype=float) for a in base]
                args[i][j] = bad
                for a, b in zip(generic.call(args), folded.call(args)):
                    a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
                    # the same bits, or both zeros, or both NaN (codegen/fold.py)
                    assert ((a.view(np.uint64) == b.view(np.uint64)) | (a == b) | (np.isnan(a) & np.isnan(b))).all(), \
                        (name, j, bad)
                cases += 1
    assert cases == 4 * sum(generic.nnz_in(i) for i, n in enumerate(generic.name_in()) if n != "p" and n not in memory)


def test_the_fixed_builds_c_equals_the_generic_c_on_the_recorded_states(fixed_model, c_model, states):
    report, result = fixed_model
    ours, theirs = load_library(result.library), load_library(c_model.build.library)
    a_fn = CompiledFunction(theirs, "sim_step_tracking")
    b_fn = CompiledFunction(ours, "sim_fixed_step_tracking")
    step = states.setup.step
    for k in range(states.n):
        args = [states.inputs[name][k] for name in step.name_in()]
        for a, b in zip(a_fn(*args), b_fn(*args)):
            assert _same_bits(a, b), k
    assert report.step_operations < c_model.report.step_operations


def test_the_fixed_generation_is_reproducible_and_says_it_is_generated(fixed_model, config, tmp_path):
    report, _ = fixed_model
    again = generate(config, tmp_path, fixed_geometry=True)
    assert again.out_dir.name == "sim_fixed" and set(again.files) == set(report.files)
    for name in report.files:
        assert (again.out_dir / name).read_bytes() == (report.out_dir / name).read_bytes(), name
        if not name.endswith(".json"):
            assert (report.out_dir / name).read_text().startswith("/* Generated by pcvcc"), name


def test_python_refuses_a_parameter_vector_whose_folded_entry_differs(config, fixed):
    config = runnable_config(config)
    layout = ParamLayout.for_arms(config.m)
    from pcvcc.controller.params import task_parameters
    p = task_parameters(config, config.task("ok-straight"))
    fixed.check(p)                               # the build's own values pass
    k = layout.field("theta_max").offset + 2
    p[k] = 2.1
    assert refused_entries(config, p) == []      # the generic step takes it ...
    with pytest.raises(FixedEntryRefused) as refused:
        fixed.check(p)                           # ... the fixed-geometry build does not
    assert str(refused.value).startswith(f"p[theta_max][3] = 2.1 differs from the fixed-geometry "
                                         f"build's {float(fixed.by_index[k])!r}: ")
    check = fixed_check_function(config, "check", fixed)
    assert list(np.flatnonzero(np.asarray(check(p)).ravel())) == [k]
    p[k] = np.nan
    assert list(np.flatnonzero(np.asarray(check(p)).ravel())) == [k]
    q = task_parameters(config, config.task("ok-straight"))
    q[layout.field("zeta").offset] *= 2          # a task's gain is not folded: still settable
    assert not np.asarray(check(q)).any() and fixed.refusal(q) is None


def test_the_c_harness_of_the_fixed_build_refuses_another_servo_model_and_runs_its_own(fixed_model, c_model, tmp_path):
    _, result = fixed_model
    done = subprocess.run([str(result.harness), "--task", "ok-straight", "--plant", "lag5", "--steps", "5",
                           "--out", str(tmp_path / "refused.csv")], capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    # lag5 tells the law of a 5 ms lag: the estimator's gains and the lag model differ from the build's
    assert "parameter entries are refused, the first gain_x[1] [1]: differs from the fixed-geometry build's 1.0 " \
           "(it is 0.5)" in done.stderr, done.stderr
    assert not (tmp_path / "refused.csv").exists()
    logs = []
    for harness in (result.harness, c_model.build.harness):
        out = tmp_path / f"{Path(harness).name}.csv"
        done = subprocess.run([str(harness), "--task", "ok-straight", "--steps", "300", "--out", str(out)],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        logs.append(out.read_text())
    assert logs[0] == logs[1]   # the closed loop of the fixed build is the generic one's, digit for digit


def test_generate_fixed_geometry_command_writes_the_fixed_model(tmp_path, capsys):
    assert main(["generate", "--fixed-geometry", "--out", str(tmp_path)]) == 0
    assert "sim_fixed_step_tracking" in capsys.readouterr().out
    assert (tmp_path / "sim_fixed" / "sim_fixed_controller.c").is_file()


# --- The fold at float precision, on random graphs compiled as a float build: exact, where
# CasADi's own substitution (double arithmetic on the folded constants) is not.

_OPS = [ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_FMIN, ca.OP_FMAX, ca.OP_LT, ca.OP_IF_ELSE_ZERO]
_UNARY = [ca.OP_NEG, ca.OP_SQ, ca.OP_SQRT, ca.OP_INV, ca.OP_SIN, ca.OP_EXP, ca.OP_FABS, ca.OP_TWICE]


def _graph(rng: np.random.Generator, n: int) -> ca.Function:
    """Random operations on 6 inputs x and 6 parameters p: chains on the parameters alone (what
    folds, with constants) and operations mixing them with x."""
    x, p = ca.SX.sym("x", 6), ca.SX.sym("p", 6)
    params = [p[i] for i in range(6)] + [ca.SX(c) for c in (0.1, 3.0, -0.7)]
    values = [x[i] for i in range(6)]

    def pick(pool: list) -> ca.SX:
        return pool[-1 - rng.integers(min(8, len(pool)))] if rng.random() < 0.7 else pool[rng.integers(len(pool))]

    for _ in range(n):
        on_params = rng.random() < 0.5
        a = pick(params)
        b = pick(params) if on_params else pick(values)
        # no division by a value that may be 0: the sign of a zero, which the fold's x*0 = 0 does
        # not keep (IEEE: -3*0 = -0), would become the sign of an infinity
        if rng.random() < 0.3:
            out = ca.SX.unary(_UNARY[rng.integers(len(_UNARY))], ca.fabs(a if on_params else a * b) + 0.5)
        else:
            op = _OPS[rng.integers(len(_OPS))]
            a, b = (a, b) if rng.random() < 0.5 else (b, a)
            out = ca.SX.binary(op, a, ca.fabs(b) + 0.5 if op == ca.OP_DIV else b)
        (params if on_params else values).append(out)
    return ca.Function("g", [x, p], [ca.vertcat(*values[6:]), ca.vertcat(*params[9:])], ["x", "p"], ["y", "z"])


def _float_library(f: ca.Function, folder: Path) -> CompiledFunction:
    """`f` generated as a float build (our emitter, emit.py's float rewrite) and compiled with the
    firmware's flags; called through a double wrapper."""
    folder.mkdir(parents=True, exist_ok=True)
    c_text, h_text = emit.casadi_c([f], "g", prefix="g", precision="float", connected=True, scheduled=[f.name()])
    (folder / "g.c").write_text(c_text)
    (folder / "g.h").write_text(h_text)
    (folder / "wrap.c").write_text(
        '#include "g.h"\nint call(const double *x, const double *p, double *y, int ny, double *z, int nz);\n'
        "int call(const double *x, const double *p, double *y, int ny, double *z, int nz) {\n"
        "  float xf[6], pf[6], yf[4096], zf[4096]; const float *arg[2]; float *res[2]; int i, rc;\n"
        "  for (i = 0; i < 6; ++i) { xf[i] = (float)x[i]; pf[i] = (float)p[i]; }\n"
        "  arg[0] = xf; arg[1] = pf; res[0] = yf; res[1] = zf; rc = g(arg, res, 0, 0, 0);\n"
        "  for (i = 0; i < ny; ++i) y[i] = yf[i];\n  for (i = 0; i < nz; ++i) z[i] = zf[i];\n  return rc;\n}\n")
    lib = folder / "libg.so"
    subprocess.run(["gcc", *flags.optimisation(), "-std=c99", "-fPIC", "-shared", str(folder / "g.c"),
                    str(folder / "wrap.c"), "-o", str(lib), "-lm"], check=True, capture_output=True, text=True)
    return lib


def _call_float(lib: Path, f: ca.Function, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    import ctypes
    so = ctypes.CDLL(str(lib))
    ny, nz = f.nnz_out(0), f.nnz_out(1)
    y, z = np.empty(ny), np.empty(nz)
    dp = ctypes.POINTER(ctypes.c_double)
    so.call(x.ctypes.data_as(dp), p.ctypes.data_as(dp), y.ctypes.data_as(dp), ny, z.ctypes.data_as(dp), nz)
    return np.concatenate([y, z])


@pytest.mark.parametrize("seed", [1, 2])
def test_the_fold_is_exact_in_float_where_casadis_substitution_is_not(tmp_path, seed):
    rng = np.random.default_rng(seed)
    f = _graph(rng, 300)
    p = np.float32(rng.uniform(-2, 2, 6)).astype(float)
    values = {i: float(p[i]) for i in range(6)}
    folded = fold.fold(f, "p", values, "float", "g")
    x_sym, p_sym = f.sx_in()
    naive = ca.Function("g", [x_sym, p_sym], f.call([x_sym, ca.DM(p)]), ["x", "p"], ["y", "z"], {"cse": True})
    libs = {tag: _float_library(g, tmp_path / tag) for tag, g in
            (("generic", f), ("folded", folded), ("naive", naive))}
    differs = 0
    for _ in range(50):
        x = rng.uniform(-3, 3, 6)
        out = {tag: _call_float(lib, f, x, p) for tag, lib in libs.items()}
        # the same bits, or both zeros, or both NaN (see codegen/fold.py)
        same = (out["generic"].view(np.uint64) == out["folded"].view(np.uint64)) | \
            (out["generic"] == out["folded"]) | (np.isnan(out["generic"]) & np.isnan(out["folded"]))
        assert same.all(), np.flatnonzero(~same)
        differs += int(np.count_nonzero(out["generic"] != out["naive"]))
    assert functions.operation_count(folded) < functions.operation_count(f)
    assert differs > 0   # the float rounding the fold keeps: a double substitution loses it
