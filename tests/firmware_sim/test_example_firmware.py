"""firmware_sim/runtime/example_firmware.c (docs/your-firmware.md): it builds from the firmware
header, the runtime (firmware_sim/runtime/, the one folder a firmware copies) and the generated
controller alone, with every build's warnings as errors, and runs (on the host here; on the
Cortex-M4F in QEMU in tests/mcu, whose link map check refuses stdio in it). Built on the host
with -DPCVCC_EXAMPLE_STDIO it says what it did and what its exit status means."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from pcvcc.codegen import flags
from pcvcc.locations import firmware_dir

# identifiers of the simulation side: a firmware header must name none of them
SIMULATION_WORDS = re.compile(r"\w*(task|path|plant)\w*", re.I)


def _cc() -> str:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler: install the Debian package gcc")
    return cc


def _build_example(tmp_path: Path, gen: Path, defines: list[str]) -> Path:
    cc, fw = _cc(), firmware_dir() / "runtime"
    strict = [*flags.warnings(), *flags.optimisation()]
    objects = []
    for src, extra in ((fw / "example_firmware.c", defines), (fw / "pcvcc_runtime.c", []),
                       (gen / "sim_controller.c", list(flags.generated_extra()))):
        obj = tmp_path / (src.stem + ".o")
        done = subprocess.run([cc, *strict, *extra, f"-I{gen}", f"-I{fw}", "-c", str(src), "-o", str(obj)],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        objects.append(str(obj))
    exe = tmp_path / "example"
    done = subprocess.run([cc, *objects, "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return exe


def test_the_example_builds_with_warnings_as_errors_and_runs_healthy_saying_nothing(c_model, tmp_path):
    """As a board builds it: no report (a firmware has no console), the exit status says it."""
    done = subprocess.run([str(_build_example(tmp_path, c_model.report.out_dir, []))], capture_output=True,
                          text=True, timeout=60)
    # 0: the parameters were taken and every one of its 2000 periods was healthy, the hands held
    assert done.returncode == 0 and done.stdout == "" and done.stderr == ""


def test_the_host_build_reports_what_it_did_and_what_its_exit_status_means(c_model, tmp_path):
    done = subprocess.run([str(_build_example(tmp_path, c_model.report.out_dir, ["-DPCVCC_EXAMPLE_STDIO"]))],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout
    ran, status = done.stdout.splitlines()
    assert ran.startswith("example_firmware: 2000 of 2000 periods of 0.001 s (double): max |r_p - r| ")
    assert ran.endswith(" m, last fault word 0 (healthy)")
    assert float(ran.split("max |r_p - r| ")[1].split(" m")[0]) < 1e-6
    assert status == "exit status 0: every period healthy, the hands held within 1e-06 m of where they started"


def test_no_header_the_example_includes_names_a_task_a_path_or_a_plant(c_model):
    cc, fw, gen = _cc(), firmware_dir() / "runtime", c_model.report.out_dir
    done = subprocess.run([cc, "-MM", f"-I{gen}", f"-I{fw}", str(fw / "example_firmware.c")],
                          capture_output=True, text=True, check=True)
    headers = [Path(h) for h in done.stdout.replace("\\\n", " ").split()[2:]]
    assert sorted(h.name for h in headers) == ["pcvcc_model.h", "pcvcc_runtime.h", "sim_controller.h",
                                               "sim_interface.h"]
    for header in headers:
        # the code, not its comments: the preprocessor keeps the directives and drops the comments
        code = subprocess.run([cc, "-fpreprocessed", "-dD", "-E", "-P", str(header)], capture_output=True,
                              text=True, check=True).stdout
        assert not SIMULATION_WORDS.findall(code), (header.name, SIMULATION_WORDS.findall(code)[:5])
