"""The Makefiles say what they run and nothing else: a comment inside a recipe is handed to the
shell and echoed by make (`make install` printed three lines of setuptools notes), so comments
stand outside the recipes."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("makefile", ["Makefile", "firmware_sim/Makefile"])
def test_no_recipe_line_is_a_comment(makefile):
    lines = (ROOT / makefile).read_text().splitlines()
    assert [ln for ln in lines if ln.startswith("\t") and ln.lstrip().startswith("#")] == []


@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_make_install_echoes_only_commands(tmp_path):
    # -n -B: what `make install` would run on a fresh machine, into a venv that is not there
    done = subprocess.run(["make", "-n", "-B", "install", f"VENV={tmp_path / 'venv'}"], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    said = done.stdout.splitlines()
    assert any("pip install" in ln for ln in said) and not [ln for ln in said if ln.lstrip().startswith("#")]
