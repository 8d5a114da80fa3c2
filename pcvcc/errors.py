"""The package's exceptions: one base class, each carrying what was wrong and what is allowed."""

from __future__ import annotations

from typing import Any, Sequence


class PcvccError(Exception):
    """Base of every error pcvcc raises on purpose.

    Args:
        message: what is wrong, in one sentence.
        value: the offending value, if there is one.
        allowed: the valid choices or range, if they can be named.
    """

    def __init__(self, message: str, *, value: Any = None, allowed: Sequence[Any] | str | None = None):
        self.value = value
        self.allowed = allowed
        text = message
        if allowed is not None:
            shown = allowed if isinstance(allowed, str) else ", ".join(str(a) for a in allowed)
            text += f" (allowed: {shown})"
        super().__init__(text)


class ConfigError(PcvccError):
    """A config file or value is invalid."""


class ModelError(PcvccError):
    """The robot description (URDF, frame, joint types) cannot be used."""


class BuildError(PcvccError):
    """A compiler or toolchain step failed or is missing."""
