"""Export the generated model's simulated plant as an FMI 2.0 or 3.0 Co-Simulation FMU
(`pcvcc plant-fmu [--fmi 3]`).

The same plant the harness steps: the generated plant step, sensor and measurement
(<name>_plant.c), the hand-written world around them (firmware_sim/pcvcc_world.c: delay line,
noise, ages, dropouts, jitter) and the plant's core firmware_sim/plant_fmu/plant_fmu.c under the
controller FMU's FMI runtime (fmu2.c / fmu3.c, fmu_common.c). The FMU holds modelDescription.xml,
documentation/index.html, sources/ (what the binary is built from) and binaries/. Same inputs,
same bytes; an FMU whose zip comment is the digest of the inputs now is not rebuilt
(codegen/fmu_export.package_fmu, which packs every FMU of pcvcc).
"""

from __future__ import annotations

from pathlib import Path

from pcvcc.codegen import fmu_layout, plant_fmu_doc, plant_fmu_xml as px
from pcvcc.codegen.fmu_export import FmuResult, gather_sources, package_fmu
from pcvcc.codegen import plant_fmu_layout as pl
from pcvcc.codegen.contract import Resolved
from pcvcc.errors import BuildError
from pcvcc.locations import work_root


def default_plant_fmu_path(name: str, fmi: int = 2) -> Path:
    """build/fmu/<name>-plant.fmu (FMI 3.0: <name>-plant-fmi3.fmu)."""
    return work_root() / "build" / "fmu" / (f"{name}-plant.fmu" if fmi == 2 else f"{name}-plant-fmi3.fmu")


def _sources(gen_dir: Path, resolved: Resolved, fmi: int) -> dict[str, bytes]:
    """sources/ of the plant's FMU, by file name."""
    rendered = {px.CONFIG_HEADER: px.render_config_header(resolved, fmi)}
    if fmi == 3:
        rendered[px.BUILD_DESCRIPTION] = px.render_build_description(resolved)
    return gather_sources(gen_dir, px.source_files(resolved, fmi) + px.header_files(resolved), px.hand_written(fmi),
                          rendered)


def export_plant_fmu(gen_dir: Path | str, out: Path | str | None = None, *, fmi: int = 2) -> FmuResult:
    """Package the plant of the generated model in `gen_dir` as an FMI `fmi`.0 Co-Simulation FMU.

    Raises:
        BuildError: generated files are missing, or the compiler or fmpy's headers are.
        ConfigError: an FMI version not offered.
    """
    fmu_layout.check_fmi(fmi)
    gen_dir = Path(gen_dir).resolve()
    name = gen_dir.name
    resolved_path = gen_dir / f"{name}_resolved.json"
    if not resolved_path.is_file():
        raise BuildError(f"no generated code for model {name!r} in {gen_dir}: run `pcvcc generate` first",
                         value=str(gen_dir))
    resolved = Resolved.load(resolved_path)
    out = Path(out).resolve() if out is not None else default_plant_fmu_path(name, fmi)
    ident, guid = pl.model_identifier(resolved), pl.plant_guid(resolved, fmi)
    members = {"modelDescription.xml": px.render_model_description(resolved, fmi).encode(),
               plant_fmu_doc.DOCUMENTATION: plant_fmu_doc.render_documentation(resolved, fmi).encode()}
    return package_fmu(members, _sources(gen_dir, resolved, fmi), px.source_files(resolved, fmi), out,
                       ident=ident, guid=guid, fmi=fmi)
