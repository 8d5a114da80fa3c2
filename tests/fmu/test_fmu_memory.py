"""The FMU wrappers under valgrind: a C importer per FMI version (fmu2_driver.c, fmu3_driver.c) built
from the FMU's own sources/ runs two live instances at any step size, rolls back, faults, ends a
run and frees, with no memory error and no leak."""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from fmpy import read_model_description

from pcvcc.codegen.fmu_export import fmi_headers_dir


def _listed_sources(fmu, sources: Path) -> list[Path]:
    if fmu.fmi == 2:
        names = read_model_description(str(fmu.path)).buildConfigurations[0].sourceFileSets[0].sourceFiles
    else:
        names = re.findall(r'<SourceFile name="([^"]+)"/>', (sources / "buildDescription.xml").read_text())
    return [sources / f for f in names]


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_a_c_importer_runs_clean_under_valgrind_memcheck(any_fmu, tmp_path):
    with zipfile.ZipFile(any_fmu.path) as zf:
        zf.extractall(tmp_path, members=[n for n in zf.namelist() if n.startswith("sources/")])
    sources = tmp_path / "sources"
    driver = tmp_path / "driver"
    build = subprocess.run(["cc", "-std=c99", "-g", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic",
                            "-Wno-unused-parameter", f"-I{sources}", f"-I{fmi_headers_dir(any_fmu.fmi)}",
                            str(Path(__file__).with_name(f"fmu{any_fmu.fmi}_driver.c")),
                            *map(str, _listed_sources(any_fmu, sources)), "-o", str(driver), "-lm"],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    done = subprocess.run(["valgrind", "-q", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=all",
                           "--show-leak-kinds=all", str(driver)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert done.stderr == ""  # -q: valgrind prints only when it finds something
    assert done.stdout.splitlines()[-1] == f"{any_fmu.model_identifier}: 0 failures"
    out = done.stdout
    assert "fault code 1 (non-finite input)" in out and "the run goes on (on_fault = continue)" in out
    assert "the FMU ends the run there (on_fault = end)" in out
    assert ("GUID {nope} does not match" if any_fmu.fmi == 2 else "instantiationToken does not match") in out
