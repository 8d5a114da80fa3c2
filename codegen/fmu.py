"""Export a generated model as an FMI 2.0 Co-Simulation FMU (`pcvcc fmu`).

The FMU holds:

* ``modelDescription.xml``, rendered from the model's resolved JSON (codegen/fmu_xml.py);
* ``sources/``: the generated controller and paths, their headers, the rendered
  ``pcvcc_fmu_config.h``, the hand-written runtime firmware_sim/pcvcc_runtime.{h,c} and
  wrapper firmware_sim/fmu2.c, all listed in
  <SourceFiles> so that `fmpy compile` (or any importer) rebuilds the binary from them; the FMI
  headers are not shipped: they belong to the importer's tool (fmpy's, at build time here);
* ``binaries/<platform>/<modelIdentifier>.so``, compiled from sources/ with the firmware flags.

Same inputs, same bytes: the XML and header carry no date, and the zip entries are sorted with
a fixed timestamp. An up-to-date FMU (same digest of every input) is not rebuilt.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path

from pcvcc.codegen import fmu_xml
from pcvcc.codegen.build import locked
from pcvcc.errors import BuildError
from pcvcc.files import atomic_path
from pcvcc.locations import firmware_dir, work_root
from pcvcc.tools import run_tool

STAMP = ".fmu-inputs.sha256"
# The firmware's warnings (firmware_sim/Makefile); CasADi's code leaves parameters unused by design.
# Only the fmi2* entry points are exported (fmi2Functions.h marks them visible).
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror",
          "-pedantic", "-Wno-unused-parameter")
ZIP_TIME = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class FmuResult:
    """What an export produced.

    Attributes:
        path: the .fmu file.
        model_identifier: its modelIdentifier (and binary's name).
        guid: its GUID.
        rebuilt: whether it was (re)written; False when it was up to date.
    """

    path: Path
    model_identifier: str
    guid: str
    rebuilt: bool


def fmi_headers_dir() -> Path:
    """The FMI 2.0 headers shipped with fmpy (fmpy/c-code).

    Raises:
        BuildError: fmpy is not installed, or has no fmi2Functions.h.
    """
    try:
        import fmpy
    except ImportError as exc:
        raise BuildError("fmpy is not installed; `pcvcc fmu` takes the FMI 2.0 headers from it "
                         "(pip install fmpy)") from exc
    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise BuildError(f"no fmi2Functions.h in {folder}: this fmpy does not ship the FMI headers",
                         value=str(folder))
    return folder


def binary_platform() -> str:
    """The FMI 2.0 binaries/ folder of this machine (fmpy's name for it: "linux64" on x86-64 Linux)."""
    import fmpy

    return fmpy.platform


def default_fmu_path(name: str) -> Path:
    """build/fmu/<name>.fmu in the checkout (or under the current directory outside one)."""
    return work_root() / "build" / "fmu" / f"{name}.fmu"


def _sources(gen_dir: Path, name: str, resolved: dict) -> dict[str, bytes]:
    """sources/ of the FMU, by file name."""
    files: dict[str, bytes] = {}
    for fname in fmu_xml.source_files(resolved) + fmu_xml.header_files(resolved):
        if fname in fmu_xml.hand_written_files():
            files[fname] = (firmware_dir() / fname).read_bytes()
        elif fname == fmu_xml.CONFIG_HEADER:
            files[fname] = fmu_xml.render_fmu_header(resolved).encode()
        else:
            path = gen_dir / fname
            if not path.is_file():
                raise BuildError(f"no {fname} in {gen_dir}: run `pcvcc generate` first", value=str(path))
            files[fname] = path.read_bytes()
    return files


def _compiler() -> list[str]:
    cc = os.environ.get("CC", "cc")
    path = shutil.which(cc)
    if path is None:
        raise BuildError(f"C compiler {cc!r} not found on PATH (set CC)", value=cc)
    return [path]


def compile_binary(sources_dir: Path, source_names: list[str], target: Path) -> None:
    """Compile the FMU's sources into the shared library `target`.

    Raises:
        BuildError: the compiler failed (its messages included).
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    cmd = (_compiler() + list(CFLAGS) + [f"-I{sources_dir}", f"-I{fmi_headers_dir()}"]
           + [str(sources_dir / s) for s in source_names] + ["-o", str(target), "-lm"])
    run_tool(cmd, "compiling the FMU's binary failed", error=BuildError)


def _write_zip(members: dict[str, bytes], out: Path) -> None:
    """A zip with sorted entries and fixed timestamps, written to a temporary file and renamed."""
    with atomic_path(out) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for arcname in sorted(members):
                info = zipfile.ZipInfo(arcname, date_time=ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = (0o755 if arcname.endswith(".so") else 0o644) << 16
                zf.writestr(info, members[arcname])


def export_fmu(gen_dir: Path | str, out: Path | str | None = None, *, name: str | None = None,
               build_dir: Path | str | None = None) -> FmuResult:
    """Package the generated model in `gen_dir` as an FMI 2.0 Co-Simulation FMU.

    Args:
        gen_dir: the model's generated folder (e.g. generated/sim).
        out: the .fmu to write (default: build/fmu/<name>.fmu).
        name: the model (default: the folder's name).
        build_dir: where sources/ and the binary are staged (default: build/fmu/<name>/).

    Returns:
        The FMU's path, identifier, GUID and whether it was rebuilt.

    Raises:
        BuildError: generated files are missing, or the compiler or fmpy's headers are.
    """
    gen_dir = Path(gen_dir).resolve()
    name = name or gen_dir.name
    resolved_path = gen_dir / f"{name}_resolved.json"
    if not resolved_path.is_file():
        raise BuildError(f"no generated code for model {name!r} in {gen_dir}: run `pcvcc generate` first",
                         value=str(gen_dir))
    resolved = json.loads(resolved_path.read_text())
    out = Path(out).resolve() if out is not None else default_fmu_path(name)
    stage = Path(build_dir).resolve() if build_dir is not None else out.parent / name
    ident = fmu_xml.model_identifier(resolved)
    guid = fmu_xml.fmu_guid(resolved)
    xml = fmu_xml.render_model_description(resolved).encode()
    sources = _sources(gen_dir, name, resolved)
    platform = binary_platform()
    h = hashlib.sha256()
    for fname in sorted(sources):
        h.update(fname.encode() + b"\0" + sources[fname] + b"\0")
    h.update(xml + b"\0" + " ".join(CFLAGS).encode() + b"\0" + platform.encode())
    h.update(f"CC={os.environ.get('CC', '')}\0".encode())
    h.update(f"out={out}\0".encode())
    digest = h.hexdigest()
    with locked(stage):
        stamp = stage / STAMP
        if out.is_file() and stamp.is_file() and stamp.read_text().strip() == digest:
            return FmuResult(path=out, model_identifier=ident, guid=guid, rebuilt=False)
        stamp.unlink(missing_ok=True)
        src_dir = stage / "sources"
        if src_dir.exists():
            shutil.rmtree(src_dir)
        src_dir.mkdir(parents=True)
        for fname, data in sources.items():
            (src_dir / fname).write_bytes(data)
        binary = stage / "binaries" / platform / f"{ident}.so"
        compile_binary(src_dir, fmu_xml.source_files(resolved), binary)
        members = {"modelDescription.xml": xml, f"binaries/{platform}/{ident}.so": binary.read_bytes()}
        members.update({f"sources/{fname}": data for fname, data in sources.items()})
        _write_zip(members, out)
        stamp.write_text(digest + "\n")
    return FmuResult(path=out, model_identifier=ident, guid=guid, rebuilt=True)
