"""The precision setting: read from the config, and float generation in single precision
throughout (maths, literals, the finiteness limit), clean under -Wdouble-promotion."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from pcvcc.codegen import emit
from pcvcc.codegen.generate import generate, is_default_config
from pcvcc.config import load_config
from pcvcc.errors import ConfigError


def _write(tmp_path, text):
    path = tmp_path / "c.toml"
    path.write_text('extends = "pcvcc:sim.toml"\n' + text)
    return path


def test_precision_defaults_to_double_and_float_is_its_own_model(config, tmp_path):
    assert config.precision == "double"
    f32 = config.at_precision("float")
    assert (f32.name, f32.precision) == ("sim_f32", "float") and not is_default_config(f32)
    assert config.at_precision("double") is config and f32.at_precision("double").name == "sim"
    own = load_config(_write(tmp_path, '[codegen]\nprecision = "float"\n'))
    assert (own.name, own.precision) == ("c", "float") and own.at_precision("float") is own   # its file's stem


def test_a_bad_precision_names_the_field_and_the_choices(tmp_path, config):
    with pytest.raises(ConfigError, match=r"codegen.precision: got 'half' \(allowed: double, float\)"):
        load_config(_write(tmp_path, '[codegen]\nprecision = "half"\n'))
    with pytest.raises(ConfigError, match="codegen.bits: unknown key"):
        load_config(_write(tmp_path, '[codegen]\nbits = 32\n'))
    with pytest.raises(ConfigError, match="unknown precision 'half'"):
        config.at_precision("half")


def test_float_c_calls_only_single_precision_maths_and_has_float_literals(config, tmp_path):
    report = generate(config.at_precision("float"), tmp_path)
    text = (report.out_dir / "sim_f32_controller.c").read_text()
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.DOTALL)
    assert "#define casadi_real float" in code and '#include "sim_f32_controller.h"' in code
    calls = set(re.findall(r"\b([a-z][a-z0-9]*)\(", code))
    assert {"sinf", "cosf", "expf", "expm1f", "sqrtf"} <= calls
    assert not calls & {"sin", "cos", "exp", "expm1", "sqrt", "fmin", "fmax", "fminf", "fmaxf"}
    literals = re.findall(r"(?<![\w.])\d+\.\d*(?:e[+-]?\d+)?f?(?![\w.])", code)
    assert literals and all(lit.endswith("f") for lit in literals)
    # the finiteness limit is the largest float, so that inf is not taken for finite
    assert "3.4028235e+38f" in code and "1.7976931348623157e+308" not in code


def test_float_c_compiles_clean_on_the_host_with_promotion_warnings(config, tmp_path):
    cc = shutil.which("cc") or shutil.which("gcc")
    report = generate(config.at_precision("float"), tmp_path)
    for part in ("controller", "plant", "paths"):
        src = report.out_dir / f"sim_f32_{part}.c"
        done = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wmissing-prototypes",
                               "-Wdouble-promotion", "-Wfloat-conversion", "-Wno-unused-parameter", "-O2", "-c",
                               str(src), "-o", str(tmp_path / f"{part}.o")], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr[-2000:]


def test_a_literal_beyond_float_range_is_refused():
    with pytest.raises(emit.BuildError, match="does not fit in a float"):
        emit.firmware_c("#ifndef casadi_int\n#define casadi_int int\n#endif\nx = 1.0000000000000000e+300;\n",
                        "t", "float")


def test_inline_fmin_fmax_are_c99s_but_for_a_nan_first_operand():
    # the helpers' text, compiled and run against glibc's fmin/fmax (CasADi evaluates with them),
    # bit for bit, ties of 0 and -0 included: equal for every pair whose first operand is a
    # number, that NaN when it is not (emit._MINMAX_HELPERS says why that is safe)
    cc = shutil.which("cc") or shutil.which("gcc")
    body = "\n".join(f"static double {n}_(double x, double y) {{\n{after}\n}}"
                     for n, (_, after) in emit._MINMAX_HELPERS.items())
    prog = body + """
#include <math.h>
#include <stdio.h>
#include <string.h>
static int same(double a, double b) { return memcmp(&a, &b, sizeof a) == 0 || (a != a && b != b); }
int main(void) {
  /* volatile: the library's fmin at run time, not GCC's folding of it (ties differ there) */
  volatile double v[] = {1.0, -2.0, 0.0, -0.0, NAN, INFINITY, -INFINITY};
  int i, j, bad = 0;
  for (i = 0; i < 7; ++i) for (j = 0; j < 7; ++j) {
    double a = fmin_(v[i], v[j]), c = fmax_(v[i], v[j]);
    if (v[i] == v[i]) bad += !same(a, fmin(v[i], v[j])) + !same(c, fmax(v[i], v[j]));
    else bad += (a == a) + (c == c);
  }
  printf("%d\\n", bad);
  return bad;
}
"""
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp, "m.c")
        src.write_text(prog)
        subprocess.run([cc, "-std=c99", "-O2", str(src), "-o", str(Path(tmp, "m")), "-lm"], check=True)
        assert subprocess.run([str(Path(tmp, "m"))]).returncode == 0
