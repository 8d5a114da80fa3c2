"""Shared fixtures: the default config, its symbolic robot and its generated C, built once per session."""

from __future__ import annotations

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
