"""A serialized FMU state is validated when it is restored: its checksum, every enumeration and
count in range, its time on the sample grid and its next instant after it, its parameters and
memory as the step could have them. Whatever the bytes, restoring and stepping never crashes or
hangs: each case runs in its own process (fmu2_state_fuzz.c) under a timeout."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import pytest

from fmpy import read_model_description

from pcvcc.codegen.fmu_export import fmi_headers_dir

CASES = 200
STEP_TIMEOUT_S = 1.0   # every doStep returns within this; 20 of them and the process's start


@pytest.fixture(scope="module")
def fuzzer(fmu_model, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("state-fuzz")
    with zipfile.ZipFile(fmu_model.path) as zf:
        zf.extractall(folder, members=[n for n in zf.namelist() if n.startswith("sources/")])
    sources = folder / "sources"
    names = read_model_description(str(fmu_model.path)).buildConfigurations[0].sourceFileSets[0].sourceFiles
    exe = folder / "state_fuzz"
    build = subprocess.run(["cc", "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wno-unused-parameter",
                            f"-I{sources}", f"-I{fmi_headers_dir(2)}", str(Path(__file__).with_name("fmu2_state_fuzz.c")),
                            *[str(sources / n) for n in names], "-o", str(exe), "-lm"],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    return exe


def _run(exe: Path, case: str, seed: int) -> str:
    done = subprocess.run([str(exe), case, str(seed)], capture_output=True, text=True,
                          timeout=20 * STEP_TIMEOUT_S + 2)
    assert done.returncode == 0, f"{case} {seed}: exit {done.returncode} {done.stderr[-500:]}"
    return done.stdout.strip()


def test_a_state_whose_task_or_next_instant_is_impossible_is_refused(fuzzer):
    assert _run(fuzzer, "task7", 0) == "refused"
    assert _run(fuzzer, "knext", 0) == "refused"


def test_randomly_mutated_states_never_crash_or_hang(fuzzer):
    """Half the mutations keep their bytes (the checksum refuses them), half are resealed with a
    new checksum (the state's validation refuses what the step could not have written, and a
    state it takes runs)."""
    outcomes = {"random": [], "resealed": []}
    for seed in range(CASES):
        case = "random" if seed % 2 else "resealed"
        outcomes[case].append(_run(fuzzer, case, seed))
    assert all(o == "refused" for o in outcomes["random"])   # a checksum over every byte
    accepted = [o for o in outcomes["resealed"] if o.startswith("accepted")]
    # every state taken was stepped through all its doSteps (an Error return ends the loop early)
    assert all(int(o.split()[1]) >= 1 for o in accepted)
    assert len(outcomes["random"]) + len(outcomes["resealed"]) == CASES
