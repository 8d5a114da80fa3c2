"""Shared fixtures: the default config, its symbolic robot and its generated C, built once per session."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from pcvcc.backends.setup import TaskSetup, setup_task
from pcvcc.codegen.build import BuildResult, build, locked
from pcvcc.codegen.generate import GenerateReport, generate
from pcvcc.config import load_config
from pcvcc.tasks.robots import robot_for


@pytest.fixture(scope="session")
def config():
    return load_config()


@pytest.fixture(scope="session")
def robot(config):
    return robot_for(config)


@pytest.fixture(scope="session")
def robots() -> Path:
    """example-robot-data's robots/ folder (a test extra, `pip install -e '.[test]'`): published
    URDFs that the bring-your-own-arm tests use unedited."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail("example-robot-data is not installed; it is a test extra: pip install -e '.[test]'")
    folder = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    assert folder.is_dir(), folder
    return folder


# --- What is slow to make is made once per session, for every pytest-xdist worker (`make test`
# runs `pytest -n auto`): in a folder all the session's workers see, under a lock, and the build
# steps' own digests (a build's stamp, an FMU's zip comment) then tell the next worker it is done.


@pytest.fixture(scope="session")
def shared_root(tmp_path_factory) -> Path:
    """The session's temporary folder that every worker sees: under xdist, the parent of the
    workers' base temporary folders (one per session, pytest-N); without xdist, the base itself."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


# --- The default config's C, generated and built once per session into a temporary folder
# (tests/codegen, tests/firmware_sim, tests/sim): the checkout's generated/ and build/ stay untouched.


@dataclass(frozen=True)
class CModel:
    generated_root: Path   # holds sim/
    build_root: Path       # holds sim/
    report: GenerateReport
    build: BuildResult


@pytest.fixture(scope="session")
def c_model(config, shared_root) -> CModel:
    root = shared_root / "c-model"
    with locked(root):   # one worker generates and builds; the others find it up to date
        report = generate(config, root / "generated")
        result = build(report.out_dir, root / "build" / config.name, name=config.name)
    return CModel(generated_root=root / "generated", build_root=root / "build", report=report, build=result)


# --- Two published arms, unedited (example-robot-data), each in a config of a few lines that
# extends the paper's: a 7-DOF Panda with its fingers after the tip frame, and a Kinova Jaco2
# with continuous joints, its chain started at its own base link and turned onto the platform.

ARM_CONFIGS = {
    "panda": """name = "panda"
extends = "pcvcc:sim.toml"
arms.left = {{ urdf = "{robots}/panda_description/urdf/panda.urdf", frame = "panda_hand_tcp" }}
arms.right = {{ urdf = "{robots}/panda_description/urdf/panda.urdf", frame = "panda_hand_tcp" }}
initial = {{ hand_l = [0.5, 0.0, 0.3], hand_r = [0.5, 0.0, 0.3] }}
tasks.hexagon.initial = {{ hand_l = [0.45, -0.5, 0.55], hand_r = [0.45, 0.5, 0.05] }}
""",
    "kinova": """name = "kinova"
extends = "pcvcc:sim.toml"
arms.left = {{ urdf = "{robots}/kinova_description/robots/kinova.urdf", base = "j2s6s200_link_base", frame = "j2s6s200_end_effector", mount_rpy = [0.0, 0.0, 1.5707963267948966] }}
arms.right = {{ urdf = "{robots}/kinova_description/robots/kinova.urdf", base = "j2s6s200_link_base", frame = "j2s6s200_end_effector", mount_rpy = [0.0, 0.0, 1.5707963267948966] }}
initial = {{ hand_l = [0.0, -0.5, 0.3], hand_r = [0.0, -0.5, 0.3] }}
tasks.hexagon.initial = {{ hand_l = [-0.5, -0.45, 0.55], hand_r = [0.5, -0.45, 0.05] }}
""",
}


@pytest.fixture(scope="session")
def arm_configs(robots, tmp_path_factory) -> dict[str, Path]:
    """The two published arms' config files (ARM_CONFIGS), by name."""
    folder = tmp_path_factory.mktemp("arm-configs")
    out = {}
    for name, text in ARM_CONFIGS.items():
        out[name] = folder / f"{name}.toml"
        out[name].write_text(text.format(robots=robots))
    return out


# --- The first second of a task (the tests' MuJoCo runs: a whole task belongs in the README's
# commands, not in every test run).


class _FirstSecond(TaskSetup):
    """A task setup whose run stops after its first second; the path is the whole task's, so
    the generated C and FMU, which know only whole tasks, run it unchanged."""

    @property
    def steps(self) -> int:
        return int(round(1.0 / self.h))


@pytest.fixture(scope="session")
def first_second():
    def make(config, task: str, plant: str = "ideal") -> TaskSetup:
        setup = setup_task(config, task, plant=plant)
        return _FirstSecond(**{f.name: getattr(setup, f.name) for f in dataclasses.fields(setup)})

    return make
