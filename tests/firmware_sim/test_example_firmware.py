"""firmware_sim/runtime/example_firmware.c, the README's "Your firmware": it builds from the firmware
header, the runtime (firmware_sim/runtime/, the one folder a firmware copies) and the generated
controller alone, with every build's warnings as errors, and runs (on the host here; on the
Cortex-M4F in QEMU in tests/mcu)."""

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


def test_the_example_builds_with_warnings_as_errors_and_runs_healthy(c_model, tmp_path):
    cc, fw, gen = _cc(), firmware_dir() / "runtime", c_model.report.out_dir
    strict = [*flags.warnings(), *flags.optimisation()]
    objects = []
    for src, extra in ((fw / "example_firmware.c", []), (fw / "pcvcc_runtime.c", []),
                       (gen / "sim_controller.c", list(flags.generated_extra()))):
        obj = tmp_path / (src.stem + ".o")
        done = subprocess.run([cc, *strict, *extra, f"-I{gen}", f"-I{fw}", "-c", str(src), "-o", str(obj)],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        objects.append(str(obj))
    exe = tmp_path / "example"
    done = subprocess.run([cc, *objects, "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    # 0: the parameters were taken and every one of its 2000 periods was healthy, the hands held
    assert subprocess.run([str(exe)], timeout=60).returncode == 0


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
