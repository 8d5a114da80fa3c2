"""Reading a config's fields: every problem of a file is collected in one pass, then reported
together, each naming the field, its value and what is allowed. A table whose dataclass declares
its fields (schema.py: each one's unit, check and default beside it) is read by `read_fields`,
its allowed keys being that dataclass's fields (`keys`)."""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from pcvcc.config.source import display_name
from pcvcc.errors import ConfigError

MISSING = object()


class FieldReader:
    """Collects every problem of a config in one pass, then raises them together.

    Args:
        source: the config as the user named it, for the message.
        path: the config file itself.
        origins: for each value of the merged tree (dotted path), the file that set it; a
            problem with a value inherited from another file names that file.
    """

    def __init__(self, source: str, path: Path | None = None, origins: dict[str, Path] | None = None):
        self.source = source
        self.path = path
        self.origins = origins or {}
        self.problems: list[str] = []

    def fail(self, where: str, message: str) -> None:
        problem = f"{self.label(where)}: {message}"
        if problem not in self.problems:   # a field read for several tasks is reported once
            self.problems.append(problem)

    def label(self, where: str) -> str:
        """`where` as a message names it: with the file it came from when another file set it."""
        origin = self.origin(where)
        return f"{where} (from {display_name(origin)})" if origin is not None and origin != self.path else where

    def origin(self, where: str) -> Path | None:
        """The file that set the value (or every value of the table) at `where`, if one did."""
        if where in self.origins:
            return self.origins[where]
        files = {f for leaf, f in self.origins.items() if leaf.startswith(where + ".")}
        return files.pop() if len(files) == 1 else None

    def table(self, data: dict, key: str, where: str, allowed: set[str], required: bool = True) -> dict:
        value = data.get(key, MISSING)
        path = f"{where}.{key}" if where else key
        if value is MISSING:
            if required:
                self.fail(path, "missing table")
            return {}
        if not isinstance(value, dict):
            self.fail(path, f"must be a table, got {value!r}")
            return {}
        self.unknown(value, path, allowed)
        return value

    def unknown(self, data: dict, where: str, allowed: set[str]) -> None:
        for key in data:
            if key not in allowed:
                near = difflib.get_close_matches(str(key), sorted(allowed), n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                self.fail(f"{where}.{key}" if where else key,
                          f"unknown key{hint} (allowed: {', '.join(sorted(allowed))})")

    def number(self, data: dict, key: str, where: str, *, default: Any = MISSING,
               positive: bool = False, nonneg: bool = False, nonzero: bool = False) -> float:
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is MISSING:
            self.fail(path, "missing value")
            return math.nan
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(path, f"must be a finite number, got {value!r}")
            return math.nan
        if positive and value <= 0:
            self.fail(path, f"must be > 0, got {value!r}")
        if nonneg and value < 0:
            self.fail(path, f"must be >= 0, got {value!r}")
        if nonzero and value == 0:
            self.fail(path, f"must be non-zero (its sign is used), got {value!r}")
        return float(value)

    def count(self, data: dict, key: str, where: str, *, default: Any = MISSING, minimum: int = 1) -> int:
        """A whole number >= minimum (periods, counts)."""
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is MISSING:
            self.fail(path, "missing value")
            return minimum
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(path, f"must be a whole number, got {value!r}")
            return minimum
        if value < minimum:
            self.fail(path, f"must be >= {minimum}, got {value!r}")
        return value

    def vector(self, data: dict, key: str, where: str, *, default: Any = MISSING) -> tuple[float, ...]:
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is MISSING:
            self.fail(path, "missing value")
            return ()
        if not isinstance(value, (list, tuple)) or not value or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
            self.fail(path, f"must be a non-empty list of finite numbers, got {value!r}")
            return ()
        return tuple(float(v) for v in value)

    def string(self, data: dict, key: str, where: str, *, default: Any = MISSING,
               choices: tuple[str, ...] | None = None) -> str:
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is MISSING:
            self.fail(path, "missing value")
            return ""
        if not isinstance(value, str) or not value:
            self.fail(path, f"must be a non-empty string, got {value!r}")
            return ""
        if choices is not None and value not in choices:
            self.fail(path, f"got {value!r} (allowed: {', '.join(choices)})")
        return value

    def boolean(self, data: dict, key: str, where: str, *, default: Any = MISSING) -> bool:
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is MISSING:
            self.fail(path, "missing value")
            return False
        if not isinstance(value, bool):
            self.fail(path, f"must be true or false, got {value!r}")
            return False
        return value

    def finish(self) -> None:
        """Raise every problem collected so far as one ConfigError."""
        if self.problems:
            lines = "\n  ".join(self.problems)
            raise ConfigError(f"invalid config {self.source}:\n  {lines}", value=self.problems)


# A field's type (as schema.py writes it) and the reader of its values
_BY_TYPE = {"float": "number", "int": "count", "str": "string", "bool": "boolean", "tuple[float, ...]": "vector"}
_SIGN = {"positive": "> 0", "nonneg": ">= 0"}

Special = Callable[[FieldReader, dict, str, str, Any], Any]


def defaulted(cls: type) -> set[str]:
    """The fields of dataclass `cls` that have a default."""
    return {f.name for f in dataclasses.fields(cls)
            if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING}


def keys(cls: type, skip: Iterable[str] = ()) -> set[str]:
    """The config keys of dataclass `cls`: its fields' (less the fields `skip` names: those the
    table's name or another table gives)."""
    skip = set(skip)
    return {f.metadata.get("key", f.name) for f in dataclasses.fields(cls) if f.name not in skip}


def read_fields(rd: FieldReader, table: dict, where: str, cls: type, base: Any = None, skip: Iterable[str] = (),
                special: dict[str, Special] | None = None) -> dict[str, Any]:
    """Every field of dataclass `cls` (less `skip`) read from `table` as its declaration says, in
    declaration order; a key not given takes `base`'s value when there is a base (an instance: a
    plant's controller settings over [controller]; or a dict by field name: a task's gains over
    [gains]), else the field's default (a field without one must be given). Returns the values by
    field name.

    A field's metadata (schema.py's `spec`) says how it is read:
        key: the field's key in the table, when it is not the field's name;
        check: "positive" or "nonneg" (a vector's every entry; an int's smallest value is 1 or
            else 0), "nonzero" (a number whose sign is used);
        below, at_least: (bound, why): the number must be < bound, or >= bound, for this reason;
        choices: the strings allowed; size: a vector's length;
        kind: a reader of `special`, called (rd, table, key, where, default), for a value no
            type reads alone (per-channel vectors, estimator gains).
    The type picks the reader otherwise: float, int, str, bool, tuple[float, ...].
    """
    out: dict[str, Any] = {}
    skip = set(skip)
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        meta, key = f.metadata, f.metadata.get("key", f.name)
        if isinstance(base, dict) and f.name in base:
            default = base[f.name]
        elif base is not None and not isinstance(base, dict):
            default = getattr(base, f.name)
        elif f.default is not dataclasses.MISSING:
            default = f.default
        else:
            default = MISSING
        check = meta.get("check")
        if "kind" in meta:
            out[f.name] = (special or {})[meta["kind"]](rd, table, key, where, default)
            continue
        reader = _BY_TYPE.get(f.type)
        if reader == "number":
            value = rd.number(table, key, where, default=default, **({check: True} if check else {}))
            bound = meta.get("below")
            if bound is not None and value >= bound[0]:
                rd.fail(f"{where}.{key}", f"must be < {bound[0]} ({bound[1]}), got {value!r}")
            bound = meta.get("at_least")
            if bound is not None and value == value and value < bound[0]:
                rd.fail(f"{where}.{key}", f"must be >= {bound[0]} ({bound[1]}), got {value!r}")
        elif reader == "count":
            value = rd.count(table, key, where, default=default, minimum=1 if check == "positive" else 0)
        elif reader == "string":
            value = rd.string(table, key, where, default=default, choices=meta.get("choices"))
        elif reader == "boolean":
            value = rd.boolean(table, key, where, default=default)
        elif reader == "vector":
            value = rd.vector(table, key, where, default=default)
            size = meta.get("size")
            if size is not None and value and len(value) != size:
                rd.fail(f"{where}.{key}", f"has {len(value)} entries, needs {size}")
            if check in _SIGN and any(not (v > 0 if check == "positive" else v >= 0) for v in value):
                rd.fail(f"{where}.{key}", f"must be {_SIGN[check]}, got {list(value)}")
        else:
            raise TypeError(f"{cls.__name__}.{f.name}: no reader for type {f.type!r} (give its metadata a kind)")
        out[f.name] = value
    return out
