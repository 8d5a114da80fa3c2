"""Tests of pcvcc.codegen.build: failures name the problem and show the compiler; up-to-date
builds are left alone."""

from __future__ import annotations

import shutil

import pytest

from pcvcc.codegen.build import build
from pcvcc.errors import BuildError


def test_an_up_to_date_build_is_not_rebuilt(c_model):
    # the session's build folder is shared (the bench builds its timing programs there with other
    # make targets): bring it to this build's inputs first, then nothing may be rebuilt
    build(c_model.report.out_dir, c_model.build.build_dir, name="sim")
    again = build(c_model.report.out_dir, c_model.build.build_dir, name="sim")
    assert not again.rebuilt and again.harness == c_model.build.harness


def test_missing_generated_code_says_to_run_generate(tmp_path):
    with pytest.raises(BuildError, match="run `pcvcc generate` first"):
        build(tmp_path / "sim", tmp_path / "build")


def test_a_compile_error_raises_build_error_with_the_compilers_message(c_model, tmp_path):
    broken = tmp_path / "sim"
    shutil.copytree(c_model.report.out_dir, broken)
    with open(broken / "sim_interface.h", "a") as fh:
        fh.write("#error deliberately broken\n")
    with pytest.raises(BuildError, match=r"(?s)failed: make \(exit status \d+\).*deliberately broken"):
        build(broken, tmp_path / "build", name="sim")
