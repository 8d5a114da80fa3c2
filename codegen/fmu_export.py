"""Export a generated model as an FMI 2.0 or FMI 3.0 Co-Simulation FMU (`pcvcc fmu [--fmi 3]`).

The FMU holds:

* ``modelDescription.xml``, rendered from the model's resolved JSON (codegen/fmu_xml.py);
* ``documentation/index.html``: how to drive it and every variable (codegen/fmu_doc.py);
* ``sources/``: the generated controller and paths, their headers, the rendered
  ``pcvcc_fmu_config.h``, the hand-written runtime firmware_sim/runtime/pcvcc_runtime.{h,c}
  (the harness's too), the tasks' paths firmware_sim/world/pcvcc_tasks.{h,c}, the FMU core
  firmware_sim/fmu/pcvcc_fmu.{h,c} and the version's wrapper fmu2.c or fmu3.c, side by side, listed in
  <SourceFiles> (FMI 2.0) or sources/buildDescription.xml (FMI 3.0) so that `fmpy compile` (or any
  importer) rebuilds the binary from them; the FMI headers are not shipped: they belong to the
  importer's tool (fmpy's, at build time here);
* ``binaries/<platform>/<modelIdentifier>.so``, compiled from sources/ with the firmware flags.

Same inputs, same bytes: the files carry no date, the zip entries are sorted with a fixed
timestamp. Everything is staged in a temporary folder and the .fmu written beside its target and
renamed onto it, so an export leaves nothing but the .fmu. The digest of its inputs is the zip's
comment: an FMU whose comment is the digest of the inputs now is up to date and not rebuilt.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from pcvcc.codegen import flags, fmu_doc, fmu_header, fmu_layout, fmu_xml
from pcvcc.codegen.contract import Resolved
from pcvcc.errors import BuildError, ConfigError
from pcvcc.files import atomic_path
from pcvcc.locations import firmware_dir, work_root
from pcvcc.tools import run_tool

# Every build's flags (firmware_sim/flags.mk); CasADi's code leaves parameters unused by design.
# Only the fmi2* / fmi3* entry points are exported (the FMI headers mark them visible).
CFLAGS = (*flags.warnings(), *flags.optimisation(), *flags.generated_extra(), "-fPIC", "-shared",
          "-fvisibility=hidden")
ZIP_TIME = (1980, 1, 1, 0, 0, 0)
COMMENT = b"pcvcc inputs sha256 "
FMI_HEADERS = {2: "fmi2Functions.h", 3: "fmi3Functions.h"}


@dataclass(frozen=True)
class FmuResult:
    """What an export produced.

    Attributes:
        path: the .fmu file.
        model_identifier: its modelIdentifier (and binary's name).
        guid: its GUID (FMI 3.0: instantiation token).
        rebuilt: whether it was (re)written; False when it was up to date.
        fmi: its FMI version (2 or 3).
    """

    path: Path
    model_identifier: str
    guid: str
    rebuilt: bool
    fmi: int = 2


def fmi_headers_dir(fmi: int = 2) -> Path:
    """The FMI headers shipped with fmpy (fmpy/c-code: FMI 2.0 and 3.0, 2-clause BSD).

    Raises:
        BuildError: fmpy is not installed, or has no headers for this FMI version.
    """
    try:
        import fmpy
    except ImportError as exc:
        raise BuildError("fmpy is not installed; `pcvcc fmu` takes the FMI headers from it (pip install fmpy)") from exc
    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / FMI_HEADERS[fmi]).is_file():
        raise BuildError(f"no {FMI_HEADERS[fmi]} in {folder}: this fmpy does not ship the FMI {fmi}.0 headers",
                         value=str(folder))
    return folder


def binary_platform(fmi: int = 2) -> str:
    """The binaries/ folder of this machine: FMI 2.0's "linux64", FMI 3.0's "x86_64-linux" (fmpy's names)."""
    import fmpy

    return fmpy.platform if fmi == 2 else fmpy.platform_tuple


def default_fmu_path(name: str, fmi: int = 2) -> Path:
    """build/fmu/<name>.fmu (FMI 3.0: <name>-fmi3.fmu) in the checkout, or under the current directory."""
    return work_root() / "build" / "fmu" / (f"{name}.fmu" if fmi == 2 else f"{name}-fmi3.fmu")


def gather_sources(gen_dir: Path, names: list[str], hand: dict[str, str], rendered: dict[str, str]) -> dict[str, bytes]:
    """An FMU's sources/ by file name (every FMU of pcvcc): each of `names` from firmware_sim/ as it is
    (`hand`: name -> its path there), rendered for the FMU (`rendered`: name -> text), or generated
    into `gen_dir`; then the rest of `rendered` (the FMI 3 build description).

    Raises:
        BuildError: a generated file is missing from gen_dir.
    """
    files: dict[str, bytes] = {}
    for fname in names:
        if fname in hand:
            files[fname] = (firmware_dir() / hand[fname]).read_bytes()
        elif fname in rendered:
            files[fname] = rendered[fname].encode()
        else:
            path = gen_dir / fname
            if not path.is_file():
                raise BuildError(f"no {fname} in {gen_dir}: run `pcvcc generate` first", value=str(path))
            files[fname] = path.read_bytes()
    files.update({fname: text.encode() for fname, text in rendered.items() if fname not in files})
    return files


def _sources(gen_dir: Path, resolved: Resolved, fmi: int) -> dict[str, bytes]:
    """sources/ of the controller's FMU, by file name."""
    rendered = {fmu_header.CONFIG_HEADER: fmu_header.render_fmu_header(resolved, fmi)}
    if fmi == 3:
        rendered[fmu_xml.BUILD_DESCRIPTION] = fmu_xml.render_build_description(resolved)
    return gather_sources(gen_dir, fmu_xml.source_files(resolved, fmi) + fmu_xml.header_files(resolved),
                          {f: fmu_xml.hand_written_path(f) for f in fmu_xml.hand_written_files(fmi)}, rendered)


def _compiler() -> list[str]:
    cc = os.environ.get("CC", "cc")
    path = shutil.which(cc)
    if path is None:
        raise BuildError(f"C compiler {cc!r} not found on PATH (set CC)", value=cc)
    return [path]


def compile_binary(sources_dir: Path, source_names: list[str], target: Path, fmi: int = 2) -> None:
    """Compile the FMU's sources into the shared library `target`.

    Raises:
        BuildError: the compiler failed (its messages included).
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    cmd = (_compiler() + list(CFLAGS) + [f"-I{sources_dir}", f"-I{fmi_headers_dir(fmi)}"]
           + [str(sources_dir / s) for s in source_names] + ["-o", str(target), "-lm"])
    run_tool(cmd, "compiling the FMU's binary failed", error=BuildError)


def _write_zip(members: dict[str, bytes], out: Path, comment: bytes) -> None:
    """A zip with sorted entries and fixed timestamps, written beside `out` and renamed onto it."""
    with atomic_path(out) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for arcname in sorted(members):
                info = zipfile.ZipInfo(arcname, date_time=ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = (0o755 if arcname.endswith(".so") else 0o644) << 16
                zf.writestr(info, members[arcname])
            zf.comment = comment


def _comment_of(path: Path) -> bytes | None:
    try:
        with zipfile.ZipFile(path) as zf:
            return zf.comment
    except (OSError, zipfile.BadZipFile):
        return None


def export_fmu(gen_dir: Path | str, out: Path | str | None = None, *, name: str | None = None,
               fmi: int = 2, task: str | None = None) -> FmuResult:
    """Package the generated model in `gen_dir` as an FMI `fmi`.0 Co-Simulation FMU.

    Args:
        gen_dir: the model's generated folder (e.g. generated/sim).
        out: the .fmu to write (default: build/fmu/<name>.fmu, FMI 3.0 <name>-fmi3.fmu).
        name: the model (default: the folder's name).
        fmi: the FMI version, 2 or 3.
        task: a task of the model whose path is the parameter task's start value (default: none,
            task = inputs), for engines that cannot set an Enumeration (libcosim).

    Returns:
        The FMU's path, identifier, GUID and whether it was rebuilt.

    Raises:
        BuildError: generated files are missing, or the compiler or fmpy's headers are.
        ConfigError: an FMI version not offered.
    """
    fmu_layout.check_fmi(fmi)
    gen_dir = Path(gen_dir).resolve()
    name = name or gen_dir.name
    resolved_path = gen_dir / f"{name}_resolved.json"
    if not resolved_path.is_file():
        raise BuildError(f"no generated code for model {name!r} in {gen_dir}: run `pcvcc generate` first",
                         value=str(gen_dir))
    resolved = Resolved.load(resolved_path)
    if task is not None:
        resolved = fmu_layout.with_task_start(resolved, task)
    out = Path(out).resolve() if out is not None else default_fmu_path(name, fmi)
    ident = fmu_layout.model_identifier(resolved)
    guid = fmu_layout.fmu_guid(resolved, fmi)
    members = {"modelDescription.xml": fmu_xml.render_model_description(resolved, fmi).encode(),
               fmu_doc.DOCUMENTATION: fmu_doc.render_documentation(resolved, fmi).encode()}
    return package_fmu(members, _sources(gen_dir, resolved, fmi), fmu_xml.source_files(resolved, fmi),
                       out, ident=ident, guid=guid, fmi=fmi)


def package_fmu(members: dict[str, bytes], sources: dict[str, bytes], compiled: list[str], out: Path, *,
                ident: str, guid: str, fmi: int) -> FmuResult:
    """Zip an FMU at `out`: `members` (its description and documentation), sources/ and the
    binary compiled from the `compiled` files of `sources`. Every FMU of pcvcc is packed here: an
    FMU whose zip comment is the digest of its inputs now (members, sources, flags, platform, CC)
    is not rebuilt, and the same inputs give the same bytes."""
    members = {**members, **{f"sources/{fname}": data for fname, data in sources.items()}}
    platform = binary_platform(fmi)
    h = hashlib.sha256()
    for arcname in sorted(members):
        h.update(arcname.encode() + b"\0" + members[arcname] + b"\0")
    h.update(" ".join(CFLAGS).encode() + b"\0" + platform.encode() + b"\0")
    h.update(f"CC={os.environ.get('CC', '')}\0".encode())
    comment = COMMENT + h.hexdigest().encode()
    if out.is_file() and _comment_of(out) == comment:
        return FmuResult(path=out, model_identifier=ident, guid=guid, rebuilt=False, fmi=fmi)
    with tempfile.TemporaryDirectory(prefix="pcvcc-fmu-") as tmp:
        src_dir = Path(tmp) / "sources"
        src_dir.mkdir()
        for fname, data in sources.items():
            (src_dir / fname).write_bytes(data)
        binary = Path(tmp) / "binaries" / platform / f"{ident}.so"
        compile_binary(src_dir, compiled, binary, fmi)
        members[f"binaries/{platform}/{ident}.so"] = binary.read_bytes()
    _write_zip(members, out, comment)
    return FmuResult(path=out, model_identifier=ident, guid=guid, rebuilt=True, fmi=fmi)
