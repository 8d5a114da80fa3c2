"""Build a generated model: the harness and a shared library, by firmware_sim/Makefile.

make decides what to recompile from timestamps, which is not enough here: the same build folder
can be fed from another generated folder (the committed generated/sim, then build/generated/sim
of an edited config), whose files may be older than the objects. So the build also keeps a
digest of every input and forces a full rebuild (make -B) when it changes.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from pcvcc.errors import BuildError
from pcvcc.files import write_text
from pcvcc.locations import firmware_dir, work_root
from pcvcc.tools import run_tool

STAMP = ".inputs.sha256"
C_INPUTS = (".c", ".h", ".ld", ".mk")


@dataclass(frozen=True)
class BuildResult:
    """What a build produced.

    Attributes:
        name: the model.
        gen_dir: the generated folder it was built from.
        build_dir: where the objects and outputs are.
        harness: the harness executable.
        library: the shared library of the generated functions.
        rebuilt: whether the inputs had changed since the last build (a full rebuild ran).
    """

    name: str
    gen_dir: Path
    build_dir: Path
    harness: Path
    library: Path
    rebuilt: bool

    def program(self, stem: str) -> Path:
        """Another program of the Makefile built into this folder ("bench_step" -> <name>_bench_step)."""
        return self.build_dir / f"{self.name}_{stem}"


def default_build_dir(name: str) -> Path:
    """build/<name>/ in the checkout (or under the current directory outside one)."""
    return work_root() / "build" / name


def files_in(*folders: Path) -> list[Path]:
    """The files directly in `folders`."""
    return [p for folder in folders for p in folder.iterdir() if p.is_file()]


def firmware_inputs(fw: Path) -> list[Path]:
    """The build inputs of firmware_sim/ (`fw`): its Makefile, flags.mk and the C, headers and
    linker script of every product folder under it (not the READMEs or the package's __init__)."""
    return sorted(p for p in fw.rglob("*") if p.is_file() and (p.name == "Makefile" or p.suffix in C_INPUTS))


def input_digest(paths: list[Path], extra: list[str]) -> str:
    """A build's inputs as one SHA-256: each file's name and bytes (in path order), then `extra`
    (flags, tools, names); a build whose stamp (STAMP in its folder) holds another is stale."""
    h = hashlib.sha256()
    for path in sorted(paths):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    for item in extra:
        h.update(item.encode() + b"\0")
    return h.hexdigest()


def stamp_is(build_dir: Path, digest: str) -> bool:
    """Whether the build in `build_dir` was made from the inputs of `digest`."""
    stamp = build_dir / STAMP
    return stamp.is_file() and stamp.read_text().strip() == digest


@contextlib.contextmanager
def locked(folder: Path) -> Iterator[None]:
    """One build at a time per folder (tests and a user may build the same model)."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _make(fw: Path, name: str, gen_dir: Path, build_dir: Path, args: list[str]) -> None:
    make = shutil.which("make")
    if make is None:
        raise BuildError("`make` not found on PATH; it drives the firmware build (firmware_sim/Makefile)")
    cmd = [make, "--no-print-directory", "-f", str(fw / "Makefile"), f"MODEL={name}", f"GEN_DIR={gen_dir}",
           f"BUILD_DIR={build_dir}"] + args
    # a parent make's -j must not leak in: the build stays one compile at a time
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    run_tool(cmd, f"building model {name!r} failed: make", error=BuildError, env=env)


def build(gen_dir: Path | str, build_dir: Path | str | None = None, *, name: str | None = None,
          targets: tuple[str, ...] = (), variables: dict[str, str] | None = None) -> BuildResult:
    """Compile the generated C in `gen_dir` and the harness into `build_dir`.

    Args:
        gen_dir: the model's generated folder (e.g. generated/sim).
        build_dir: where to build (default: build/<name>/).
        name: the model (default: the folder's name).
        targets: further Makefile targets to make after the default ones (e.g. "bench").
        variables: Makefile variables for those targets (e.g. QP_DIR; make's timestamps decide
            for the files they name, they are not in the digest).

    Raises:
        BuildError: no generated code there, make or the compiler is missing, or a compile failed
            (with the compiler's messages).
    """
    gen_dir = Path(gen_dir).resolve()
    name = name or gen_dir.name
    build_dir = Path(build_dir).resolve() if build_dir is not None else default_build_dir(name)
    fw = firmware_dir()
    if not (gen_dir / f"{name}_interface.h").is_file():
        raise BuildError(f"no generated code for model {name!r} in {gen_dir}: run `pcvcc generate` first",
                         value=str(gen_dir))
    for path in (gen_dir, build_dir, fw):
        if any(ch.isspace() for ch in str(path)):
            raise BuildError(f"make cannot handle white space in paths: {path}", value=str(path))
    extra = [f"{k}={v}" for k, v in sorted((variables or {}).items())]
    with locked(build_dir):
        # CC and OPT: the Makefile's inputs from the environment
        digest = input_digest(files_in(gen_dir) + firmware_inputs(fw), [f"{var}={os.environ.get(var, '')}" for var in ("CC", "OPT")])
        stamp = build_dir / STAMP
        rebuilt = not stamp_is(build_dir, digest)
        try:
            # make's timestamps decide for the inputs outside the digest (e.g. QP_DIR's files)
            _make(fw, name, gen_dir, build_dir, (["-B"] if rebuilt else []) + ["all", *targets, *extra])
        except BuildError:
            stamp.unlink(missing_ok=True)
            raise
        write_text(stamp, digest + "\n")
    return BuildResult(name=name, gen_dir=gen_dir, build_dir=build_dir, harness=build_dir / f"{name}_harness",
                       library=build_dir / f"lib{name}.so", rebuilt=rebuilt)
