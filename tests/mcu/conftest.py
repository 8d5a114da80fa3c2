"""The Cortex-M builds and emulator runs, once per session: both targets built into a temporary
folder, the ok-straight states recorded once, each target's report run once."""

from __future__ import annotations

import os

import pytest

from pcvcc.codegen.cross import missing_toolchain
from pcvcc.mcu import records
from pcvcc.mcu.mcu_report import run_target


def _need_toolchain() -> None:
    reason = missing_toolchain()
    if reason is None:
        return
    if os.environ.get("CI"):  # CI installs the packages (make test): there these tests must run
        pytest.fail(f"CI without the MCU toolchain: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def mcu_root(tmp_path_factory):
    _need_toolchain()
    return tmp_path_factory.mktemp("mcu")


@pytest.fixture(scope="session")
def mcu_states(config):
    _need_toolchain()
    return records.record_states(config)


@pytest.fixture(scope="session")
def mcu_results(config, mcu_states, mcu_root):
    """target -> TargetResult (build and figures)."""
    return {t: run_target(config, t, mcu_states, mcu_root, lambda msg: None) for t in ("cortex-m7", "cortex-m4f")}
