"""The FMU's wrapper under valgrind: a C importer (fmu2_driver.c) built from the FMU's own
sources/ steps, rolls back, faults and frees, with no memory error and no leak."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from fmpy import read_model_description

from pcvcc.codegen.fmu import fmi_headers_dir


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_a_c_importer_runs_clean_under_valgrind_memcheck(fmu_model, tmp_path):
    with zipfile.ZipFile(fmu_model.path) as zf:
        zf.extractall(tmp_path, members=[n for n in zf.namelist() if n.startswith("sources/")])
    sources = tmp_path / "sources"
    md = read_model_description(str(fmu_model.path))
    listed = [sources / f for f in md.buildConfigurations[0].sourceFileSets[0].sourceFiles]
    driver = tmp_path / "driver"
    build = subprocess.run(["cc", "-std=c99", "-g", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic",
                            "-Wno-unused-parameter", f"-I{sources}", f"-I{fmi_headers_dir()}",
                            str(Path(__file__).with_name("fmu2_driver.c")), *map(str, listed), "-o", str(driver),
                            "-lm"], capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    done = subprocess.run(["valgrind", "-q", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=all",
                           "--show-leak-kinds=all", str(driver)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert done.stderr == ""  # -q: valgrind prints only when it finds something
    assert done.stdout.splitlines()[-1] == f"{fmu_model.model_identifier}: 0 failures"
    assert "fault code 1 (non-finite input)" in done.stdout and "GUID {nope} does not match" in done.stdout
