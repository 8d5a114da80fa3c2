"""Shared fixtures: the default config, its symbolic robot and its generated C, built once per session."""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from pathlib import Path

import pytest

from pcvcc.codegen.build import BuildResult, build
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


# --- The default config's C, generated and built once per session into a temporary folder
# (tests/codegen, tests/firmware_sim, tests/sim): the checkout's generated/ and build/ stay untouched.


@dataclass(frozen=True)
class CModel:
    generated_root: Path   # holds sim/
    build_root: Path       # holds sim/
    report: GenerateReport
    build: BuildResult


@pytest.fixture(scope="session")
def c_model(config, tmp_path_factory) -> CModel:
    root = tmp_path_factory.mktemp("c-model")
    report = generate(config, root / "generated")
    result = build(report.out_dir, root / "build" / config.name, name=config.name)
    return CModel(generated_root=root / "generated", build_root=root / "build", report=report, build=result)
