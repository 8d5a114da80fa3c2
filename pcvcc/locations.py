"""Where pcvcc finds its own files and puts what it makes.

Installed normally (a wheel), pcvcc keeps everything it needs inside the package: the shipped
configs, URDFs, the C++ helper's source and the hand-written C (firmware_sim/, installed as
pcvcc.firmware_sim). What it makes (generated C, builds, results) goes under the current
directory. Run from a source checkout (an editable install), it goes under the checkout instead,
and the default config's C is the committed generated/ there.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def checkout_root() -> Path | None:
    """The source checkout this package is imported from, or None for an installed copy.

    A checkout is recognised by its pyproject.toml, which names this project, beside the package.
    """
    pyproject = PACKAGE_DIR.parent / "pyproject.toml"
    try:
        project = tomllib.loads(pyproject.read_text()).get("project", {})
    except (OSError, tomllib.TOMLDecodeError):
        return None
    return PACKAGE_DIR.parent if project.get("name") == "pcvcc" else None


def work_root() -> Path:
    """The folder that holds generated/, build/ and results/ by default: the checkout, or the
    current directory outside one."""
    return checkout_root() or Path.cwd()


def results_root() -> Path:
    """Where the commands write their results by default: results/ beside build/ (the checkout's,
    or the current directory's outside one), wherever the command runs."""
    return work_root() / "results"


def firmware_dir() -> Path:
    """The hand-written C (firmware_sim/), as installed (pcvcc.firmware_sim) or in the checkout."""
    import pcvcc.firmware_sim

    return Path(pcvcc.firmware_sim.__file__).resolve().parent


def cache_dir() -> Path:
    """Where slow, machine-specific products are kept between runs (the C++ helper's build).

    Returns:
        ``$PCVCC_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/pcvcc``, else ``~/.cache/pcvcc``.
    """
    if os.environ.get("PCVCC_CACHE_DIR"):
        return Path(os.environ["PCVCC_CACHE_DIR"]).expanduser().resolve()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return (base / "pcvcc").resolve()
