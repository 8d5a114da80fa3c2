"""The default config's FMUs, FMI 2.0 and FMI 3.0, exported once per session (for every xdist
worker: shared_root) from the session's generated C (c_model)."""

from __future__ import annotations

import pytest

from pcvcc.codegen.build import locked
from pcvcc.codegen.fmu_export import FmuResult, export_fmu


@pytest.fixture(scope="session")
def fmu_folder(shared_root):
    return shared_root / "fmu"


@pytest.fixture(scope="session")
def fmu_model(c_model, config, fmu_folder) -> FmuResult:
    with locked(fmu_folder):   # exported by one worker; the others find its digest up to date
        return export_fmu(c_model.generated_root / config.name, fmu_folder / f"{config.name}.fmu", name=config.name)


@pytest.fixture(scope="session")
def fmu3_model(c_model, config, fmu_folder) -> FmuResult:
    with locked(fmu_folder):
        return export_fmu(c_model.generated_root / config.name, fmu_folder / f"{config.name}-fmi3.fmu",
                          name=config.name, fmi=3)


@pytest.fixture(scope="session", params=[2, 3], ids=["fmi2", "fmi3"])
def any_fmu(request, fmu_model, fmu3_model) -> FmuResult:
    """Each of the two FMUs in turn."""
    return fmu_model if request.param == 2 else fmu3_model
