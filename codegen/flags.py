"""The compile flags of every build, read from firmware_sim/flags.mk (the one place they are
written; the host Makefile includes the same file)."""

from __future__ import annotations

import re
from functools import lru_cache

from pcvcc.errors import BuildError
from pcvcc.locations import firmware_dir

FLAGS_FILE = "flags.mk"
_LINE = re.compile(r"^(PCVCC_[A-Z0-9_]+)\s*:=\s*(.*)$")


@lru_cache(maxsize=1)
def _read() -> dict[str, tuple[str, ...]]:
    path = firmware_dir() / FLAGS_FILE
    out = {}
    for line in path.read_text().splitlines():
        m = _LINE.match(line.strip())
        if m:
            out[m.group(1)] = tuple(m.group(2).split())
    for key in ("PCVCC_WARNINGS", "PCVCC_OPT", "PCVCC_GENERATED"):
        if key not in out:
            raise BuildError(f"{path} does not set {key}", value=str(path))
    return out


def warnings() -> tuple[str, ...]:
    """-std=c99 and the warnings every file is compiled with (errors)."""
    return _read()["PCVCC_WARNINGS"]


def optimisation() -> tuple[str, ...]:
    return _read()["PCVCC_OPT"]


def target_optimisation(target: str) -> tuple[str, ...]:
    """The optimisation flags of the generated C on a Cortex-M target ("cortex-m7": PCVCC_OPT_CORTEX_M7).

    Raises:
        BuildError: flags.mk has no line for the target.
    """
    key = "PCVCC_OPT_" + target.upper().replace("-", "_")
    flags = _read().get(key)
    if flags is None:
        raise BuildError(f"{firmware_dir() / FLAGS_FILE} does not set {key}", value=key)
    return flags


def generated_extra() -> tuple[str, ...]:
    """What the generated C needs on top (CasADi leaves parameters unused)."""
    return _read()["PCVCC_GENERATED"]
