"""Named vectors: where each named entry of a flat vector sits (the controller's parameters p,
its memory, a plant's data), so that the step, the generated header, the FMU and the backends
all read one layout."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import casadi as ca
import numpy as np


def scalar_names(fields: Iterable[tuple[str, int]]) -> list[str]:
    """One name per entry of a vector laid out as (name, size) fields, FMI structured style:
    `zeta`, `theta_lp[1]` (1-based). The FMU's variables and the Python backends use it."""
    return [name if size == 1 else f"{name}[{i + 1}]" for name, size in fields for i in range(size)]


@dataclass(frozen=True)
class Field:
    """One named slice of a vector."""

    name: str
    offset: int
    size: int
    unit: str
    description: str


@dataclass(frozen=True)
class Layout:
    """Where each named field sits in a flat vector."""

    fields: tuple[Field, ...]

    @classmethod
    def of(cls, specs: Iterable[tuple[str, str, str, str]], sizes: dict[str, int]) -> "Layout":
        """From (name, size key, unit, description) specs, each size key looked up in `sizes`."""
        out, offset = [], 0
        for name, size, unit, desc in specs:
            out.append(Field(name, offset, sizes[size], unit, desc))
            offset += sizes[size]
        return cls(tuple(out))

    @property
    def size(self) -> int:
        return sum(f.size for f in self.fields)

    def field(self, name: str) -> Field:
        return next(f for f in self.fields if f.name == name)

    def span(self, first: str, last: str) -> tuple[int, int]:
        """(offset, size) of the contiguous run of fields from `first` to `last`."""
        a, b = self.field(first), self.field(last)
        return a.offset, b.offset + b.size - a.offset

    def unpack(self, x: ca.SX) -> dict[str, ca.SX]:
        """The named slices of a symbolic vector."""
        return {f.name: x[f.offset:f.offset + f.size] for f in self.fields}

    def pack(self, values: dict) -> np.ndarray:
        """The flat vector of named values (each a scalar or an array of the field's size)."""
        x = np.empty(self.size)
        for f in self.fields:
            v = np.atleast_1d(np.asarray(values[f.name], dtype=float))
            if v.size != f.size:
                raise ValueError(f"{f.name} needs {f.size} values, got {v.size}")
            x[f.offset:f.offset + f.size] = v
        return x

    def packed(self, values: dict) -> ca.SX:
        """The flat symbolic vector of named SX values, in field order."""
        return ca.vertcat(*[ca.vec(values[f.name]) for f in self.fields])
