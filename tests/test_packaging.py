"""The distribution: one `pcvcc` package (model/ and codegen/ mapped into it), its data files, and
a normal (non-editable) install that works."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return next(out.glob("pcvcc-*.whl"))


def test_wheel_maps_model_and_codegen_into_pcvcc_and_ships_data(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.startswith("pcvcc-")}
    assert tops == {"pcvcc"}, f"bare top-level names would collide in site-packages: {tops}"
    for need in ("pcvcc/cli.py", "pcvcc/controller/step.py", "pcvcc/sim/runner.py", "pcvcc/bench/__init__.py",
                 "pcvcc/model/robot.py", "pcvcc/model/urdf/sawyer6.urdf", "pcvcc/model/urdf/ur5.urdf",
                 "pcvcc/model/cpp/pinocchio_fk.cpp", "pcvcc/configs/sim.toml",
                 "pcvcc/configs/experiment.toml", "pcvcc/codegen/__init__.py"):
        assert need in names, need


def test_normal_install_loads_config_and_builds_the_model(wheel, tmp_path):
    target = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target), str(wheel)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    code = ("import pcvcc, pcvcc.config as c; cfg = c.load_config(); "
            "from pcvcc.sim.runner import setup_task; import pcvcc.cli, pcvcc.bench, pcvcc.codegen.generate; "
            "setup_task(cfg, 'ok-straight'); print(pcvcc.__file__, cfg.left.urdf)")
    # run from tmp_path so that the source tree is not importable: only the installed copy is
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                          env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin",
                               "HOME": str(Path.home())})
    assert proc.returncode == 0, proc.stderr
    assert str(target) in proc.stdout.split()[0] and str(target) in proc.stdout.split()[1]
