"""Config files: "pcvcc:NAME" paths, TOML parsing and the `extends` chain."""

from __future__ import annotations

import tomllib
from pathlib import Path

from pcvcc.errors import ConfigError
from pcvcc.model import URDF_DIR

PACKAGE_PREFIX = "pcvcc:"
CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"
DEFAULT_CONFIG = "pcvcc:sim.toml"


def resolve_path(text: str, relative_to: Path) -> Path:
    """A config path: "pcvcc:NAME" is shipped with the package, anything else is relative to the
    file that names it."""
    if text.startswith(PACKAGE_PREFIX):
        name = text[len(PACKAGE_PREFIX):]
        for folder in (CONFIG_DIR, URDF_DIR):
            if (folder / name).exists():
                return folder / name
        return (URDF_DIR if name.endswith(".urdf") else CONFIG_DIR) / name
    path = Path(text)
    return path if path.is_absolute() else (relative_to / path).resolve()


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def read_toml(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict[str, Path]]:
    """The merged TOML tree of `path` and its `extends` chain, and for each arm the folder its
    URDF path is relative to.

    Raises:
        ConfigError: a file is missing, not TOML, or the chain loops.
    """
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}", value=str(path))
    if path in seen:
        raise ConfigError(f"config extends itself: {' -> '.join(map(str, seen + (path,)))}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path} is not valid TOML: {exc}", value=str(path)) from exc
    arm_dirs = {side: path.parent for side in data.get("arms", {}) if isinstance(data.get("arms"), dict)}
    parent = data.pop("extends", None)
    if parent is None:
        return data, arm_dirs
    if not isinstance(parent, str):
        raise ConfigError(f"{path}: extends must be a path string, got {parent!r}", value=parent)
    base, base_dirs = read_toml(resolve_path(parent, path.parent), seen + (path,))
    return _merge(base, data), {**base_dirs, **arm_dirs}
