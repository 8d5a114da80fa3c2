"""Paths of the user's own in C (pcvcc.codegen.path_lookup): the table lookup's body written by
us, against CasADi's evaluation of the same MX Function (the Python backend's), bit for bit.

The shapes the carry does not have: hands with knots at different times (the joined table's
rows repeat a hand's segment), a hand that stays at its start, minimum-jerk and spline segments,
a scale other than 1. Each path is compiled on its own with the firmware's flags.
"""

from __future__ import annotations

import subprocess

import casadi as ca
import numpy as np
import pytest

from pcvcc.codegen import emit, flags, functions, path_lookup
from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.config.schema import PathSpec
from pcvcc.errors import BuildError
from pcvcc.tasks.paths import path_function
from pcvcc.tasks.segments import joint_table

LEFT = ((0.0, 0.0, 0.0, 0.0), (0.7, 0.1, -0.05, 0.02), (2.0, 0.15, 0.0, 0.1), (2.5, 0.15, 0.0, 0.1))
RIGHT = ((0.0, 0.0, 0.0, 0.0), (1.1, -0.1, 0.05, 0.0), (1.9, 0.0, 0.1, -0.03), (3.2, 0.05, 0.0, 0.0),
         (4.0, 0.0, 0.0, 0.0))
START = np.array([0.5, 0.2, 0.6, 0.5, -0.2, 0.6])
SPECS = {
    "minjerk_apart": PathSpec(kind="waypoints", interp="min-jerk", l=LEFT, r=RIGHT),
    "spline_apart": PathSpec(kind="waypoints", interp="spline", scale=0.7, l=LEFT, r=RIGHT),
    "spline_one_still": PathSpec(kind="waypoints", interp="spline", l=LEFT[:1], r=RIGHT),
    "csv_same_knots": PathSpec(kind="csv", l=LEFT, r=tuple((t, -x, z, y) for t, x, y, z in LEFT)),
}


def _compiled(f: ca.Function, stem: str, folder) -> CompiledFunction:
    c_text, h_text = emit.casadi_c([f], stem, prefix=stem)
    (folder / f"{stem}.c").write_text(c_text)
    (folder / f"{stem}.h").write_text(h_text)
    lib = folder / f"lib{stem}.so"
    subprocess.run(["gcc", *flags.warnings(), *flags.optimisation(), *flags.generated_extra(), "-fPIC", "-shared",
                    str(folder / f"{stem}.c"), "-o", str(lib), "-lm"], check=True, capture_output=True, text=True)
    return CompiledFunction(load_library(lib), f.name())


def _times(spec: PathSpec) -> np.ndarray:
    knots = np.unique(np.r_[[row[0] for row in spec.l], [row[0] for row in spec.r]])
    return np.r_[knots, np.nextafter(knots, -np.inf), np.nextafter(knots, np.inf), 0.5 * (knots[:-1] + knots[1:]),
                 -0.3, knots[-1] + 2.0, np.linspace(0.0, knots[-1] + 0.5, 601)]


@pytest.mark.parametrize("label", list(SPECS))
def test_the_compiled_lookup_is_casadis_evaluation_to_the_bit(label, tmp_path):
    spec = SPECS[label]
    name = f"lk_path_{label}"
    f = functions.renamed(path_function(spec, 5.0, START, name=name), name)
    assert path_lookup.has_lookup(f)
    compiled = _compiled(f, f"lk_{label}", tmp_path)
    for t in _times(spec):
        want = [np.asarray(v).ravel() for v in f(t)]
        got = compiled(t)
        assert all(g.tobytes() == w.tobytes() for g, w in zip(got, want)), f"t = {t!r}"
    # the body is the lookup and the call: CasADi's copies of the row and outputs are gone
    c_text = (tmp_path / f"lk_{label}.c").read_text()
    assert "casadi_nan ?" not in c_text and "casadi_low(t, casadi_c" in c_text


def test_the_joined_table_repeats_a_hand_s_row_where_only_the_other_has_a_knot():
    a = (np.array([0.0, 1.0, 3.0]), np.array([[10.0], [11.0], [12.0]]))
    b = (np.array([0.0, 2.0]), np.array([[20.0], [21.0]]))
    knots, table = joint_table([a, b])
    assert knots.tolist() == [0.0, 1.0, 2.0, 3.0]
    assert table.tolist() == [[10.0, 20.0], [11.0, 20.0], [11.0, 21.0], [12.0, 21.0]]


def test_a_path_without_motion_stays_an_sx_function_and_casadis_c():
    spec = PathSpec(kind="waypoints", interp="spline", l=LEFT[:1], r=RIGHT[:1])
    f = functions.renamed(path_function(spec, 5.0, START, name="still"), "still")
    assert f.is_a("SXFunction") and not path_lookup.has_lookup(f)


def test_casadis_c_of_another_form_is_refused_naming_the_path():
    spec = SPECS["spline_apart"]
    f = functions.renamed(path_function(spec, 5.0, START, name="lk_refused"), "lk_refused")
    gen = ca.CodeGenerator("lk_refused.c", dict(emit.casadi_options(), prefix="lk_refused"))
    gen.add(f)
    text = gen.dump().replace("casadi_low(*cr,", "casadi_low2(*cr,")
    with pytest.raises(BuildError, match="lk_refused: 0 table lookups in CasADi's C of the path"):
        path_lookup.replace_lookup_body(text, f)


def test_only_what_nothing_names_is_dropped():
    text = ("#define casadi_c0 CASADI_PREFIX(c0)\n#define casadi_c1 CASADI_PREFIX(c1)\n"
            "static const casadi_real casadi_c0[2] = {1., 2.};\nstatic const casadi_real casadi_c1[2] =\n  {3., 4.};\n"
            "static casadi_real casadi_sq(casadi_real x) { return x*x;}\n"
            "static void casadi_copy(const casadi_real* x, casadi_int n, casadi_real* y) {\n  y[0] = x[0];\n}\n"
            "int f(void) { return casadi_c0[0] + casadi_sq(2.); }\n")
    out = path_lookup.drop_unused(text)
    assert "casadi_c0[2]" in out and "casadi_sq(casadi_real x)" in out
    assert "casadi_c1[2]" not in out and "casadi_copy(const" not in out and "{3., 4.}" not in out
