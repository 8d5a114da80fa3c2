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


# Keys that say the same thing two ways: a file that sets one drops the other from the files it
# extends (a start pose given as hand targets replaces inherited joint angles, and back).
ALTERNATIVES = {"theta_l": "hand_l", "hand_l": "theta_l", "theta_r": "hand_r", "hand_r": "theta_r"}


def display_name(path: Path) -> str:
    """A config file as the user would write it: "pcvcc:NAME" for a shipped one."""
    path = Path(path)
    return f"{PACKAGE_PREFIX}{path.name}" if path.parent == CONFIG_DIR else str(path)


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for key, value in over.items():
        if key in ALTERNATIVES and ALTERNATIVES[key] not in over:   # both in one file: load reports it
            out.pop(ALTERNATIVES[key], None)
        # a path that names its kind is a new path: nothing of the inherited one (another kind's
        # waypoints, say) carries over
        replaces = key == "path" and isinstance(value, dict) and "kind" in value
        if isinstance(value, dict) and isinstance(out.get(key), dict) and not replaces:
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _leaves(data: dict, prefix: str = "") -> list[str]:
    """The dotted paths of every value that is not a table ("tasks.hexagon.initial.theta_l")."""
    out = []
    for key, value in data.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        out += _leaves(value, path) if isinstance(value, dict) else [path]
    return out


def read_toml_with_origins(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict[str, Path], dict[str, Path]]:
    """The merged TOML tree of `path` and its `extends` chain, for each arm the folder its URDF
    path is relative to, and for every value of the merged tree (by dotted path) the file that set
    it, so that a message about an inherited field can name the file it came from.

    Raises:
        ConfigError: a file is missing, not TOML, or the chain loops.
    """
    if not path.is_file():
        where = f" (the extends of {seen[-1]})" if seen else ""
        raise ConfigError(f"config file not found: {path}{where}", value=str(path))
    if path in seen:
        raise ConfigError(f"config extends itself: {' -> '.join(map(str, seen + (path,)))}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path} is not valid TOML: {exc}", value=str(path)) from exc
    arm_dirs = {side: path.parent for side in data.get("arms", {}) if isinstance(data.get("arms"), dict)}
    parent = data.pop("extends", None)
    own = {leaf: path for leaf in _leaves(data)}
    if parent is None:
        return data, arm_dirs, own
    if not isinstance(parent, str):
        raise ConfigError(f"{path}: extends must be a path string, got {parent!r}", value=parent)
    base, base_dirs, base_origins = read_toml_with_origins(resolve_path(parent, path.parent), seen + (path,))
    merged = _merge(base, data)
    origins = {leaf: own.get(leaf) or base_origins[leaf] for leaf in _leaves(merged)}
    return merged, {**base_dirs, **arm_dirs}, origins
