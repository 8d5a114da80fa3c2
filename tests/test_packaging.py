"""The distribution: one `pcvcc` package (model/, codegen/ and firmware_sim/ mapped into it), its
data files, and a normal (non-editable) install outside the checkout that generates, builds,
runs the C backend and exports the FMU."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    # built from a copy of the sources as git sees them (tracked, or new and not ignored), so that
    # nothing left in the checkout's build/ (setuptools' build/lib among it) can slip in
    src = tmp_path_factory.mktemp("source")
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split("\0")
    for name in filter(None, files):
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, src / name)
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(src)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    (out / "pip-output.txt").write_text(proc.stdout + proc.stderr)
    return next(out.glob("pcvcc-*.whl"))


def test_pip_wheel_is_quiet_the_package_list_matching_the_tree(wheel):
    """A folder missing from [tool.setuptools] packages made setuptools print ~130 lines of
    BuildBackendWarning, which makes a good install look broken."""
    said = (wheel.parent / "pip-output.txt").read_text()
    assert "Warning" not in said, said


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                           str(wheel)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return target


def _pcvcc(installed: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    """`pcvcc ARGS` from the installed copy only: run from a folder outside the checkout, with
    the install first on the path (the dependencies come from this interpreter's site-packages)."""
    return subprocess.run([sys.executable, "-m", "pcvcc", *args], capture_output=True, text=True, cwd=cwd,
                          env={"PYTHONPATH": str(installed), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())})


def test_wheel_maps_model_codegen_and_firmware_into_pcvcc_and_ships_data(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.startswith("pcvcc-")}
    assert tops == {"pcvcc"}, f"bare top-level names would collide in site-packages: {tops}"
    for need in ("pcvcc/cli.py", "pcvcc/controller/step.py", "pcvcc/backends/python.py", "pcvcc/bench/__init__.py",
                 "pcvcc/model/robot.py", "pcvcc/model/urdf/sawyer6.urdf", "pcvcc/model/urdf/ur5.urdf",
                 "pcvcc/model/cpp/pinocchio_fk.cpp", "pcvcc/configs/sim.toml", "pcvcc/configs/experiment.toml",
                 "pcvcc/codegen/__init__.py", "pcvcc/firmware_sim/Makefile", "pcvcc/firmware_sim/flags.mk"):
        assert need in names, need
    # every file of firmware_sim/'s product folders ships, in its folder (the build reads them there)
    shipped = {n.removeprefix("pcvcc/") for n in names if n.startswith("pcvcc/firmware_sim/")}
    products = [str(p.relative_to(ROOT)) for p in (ROOT / "firmware_sim").glob("*/*")
                if p.is_file() and p.parent.name != "__pycache__"]
    assert "firmware_sim/runtime/pcvcc_runtime.c" in products and "firmware_sim/mcu/mcu_cortexm.ld" in products
    assert sorted(set(products) - shipped) == []


def test_normal_install_loads_config_and_sets_up_a_task(installed, tmp_path):
    code = ("import pcvcc, pcvcc.config as c; cfg = c.load_config(); "
            "from pcvcc.backends.setup import setup_task; import pcvcc.cli, pcvcc.bench, pcvcc.codegen.generate; "
            "from pcvcc.locations import checkout_root, firmware_dir; assert checkout_root() is None; "
            "setup_task(cfg, 'ok-straight'); print(pcvcc.__file__, cfg.left.urdf, firmware_dir())")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                          env={"PYTHONPATH": str(installed), "PATH": "/usr/bin:/bin", "HOME": str(Path.home())})
    assert proc.returncode == 0, proc.stderr
    assert all(str(installed) in word for word in proc.stdout.split())


def test_normal_install_generates_builds_runs_the_c_backend_and_exports_the_fmu(installed, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    done = _pcvcc(installed, work, "generate")
    assert done.returncode == 0, done.stderr
    assert (work / "generated" / "sim" / "sim_controller.c").is_file()
    # the same bytes as the checkout's committed tree: generation does not depend on where pcvcc is
    for name in ("sim_controller.c", "sim_interface.h", "sim_simulation.h", "sim_resolved.json"):
        assert (work / "generated" / "sim" / name).read_bytes() == (ROOT / "generated" / "sim" / name).read_bytes()
    done = _pcvcc(installed, work, "build")
    assert done.returncode == 0, done.stderr
    assert (work / "build" / "sim" / "sim_harness").is_file()
    done = _pcvcc(installed, work, "run", "ok-straight", "--backend", "c", "--json", "--no-plots")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["backend"] == "c" and summary["max_track_err"] < 1.5e-6
    assert (work / "results" / "sim" / "ok-straight-pcvcc-c" / "log.npz").is_file()
    done = _pcvcc(installed, work, "fmu", "--out", str(work / "out" / "sim.fmu"))
    assert done.returncode == 0, done.stderr
    with zipfile.ZipFile(work / "out" / "sim.fmu") as zf:
        assert "binaries/linux64/pcvcc_sim.so" in zf.namelist()
    done = _pcvcc(installed, work, "fmu", "--fmi", "3", "--out", str(work / "out" / "sim3.fmu"))
    assert done.returncode == 0, done.stderr
    with zipfile.ZipFile(work / "out" / "sim3.fmu") as zf:
        assert "binaries/x86_64-linux/pcvcc_sim.so" in zf.namelist()
    assert sorted(p.name for p in (work / "out").iterdir()) == ["sim.fmu", "sim3.fmu"]
