"""The default config's FMU, exported once per session from the session's generated C (c_model)."""

from __future__ import annotations

import pytest

from pcvcc.codegen.fmu import FmuResult, export_fmu


@pytest.fixture(scope="session")
def fmu_model(c_model, config, tmp_path_factory) -> FmuResult:
    folder = tmp_path_factory.mktemp("fmu")
    # staged beside the .fmu (export_fmu's default), where run_fmu's export finds it up to date
    return export_fmu(c_model.generated_root / config.name, folder / f"{config.name}.fmu", name=config.name)
