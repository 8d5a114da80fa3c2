"""Shared fixtures: the default config and its symbolic robot, built once per session."""

from __future__ import annotations

import pytest

from pcvcc.config import load_config
from pcvcc.sim.runner import robot_for


@pytest.fixture(scope="session")
def config():
    return load_config()


@pytest.fixture(scope="session")
def robot(config):
    return robot_for(config)
