"""The package's exceptions: one base class, each carrying what was wrong and what is allowed."""

from __future__ import annotations

import functools
from typing import Any, Callable, Sequence

import numpy as np

# The exit statuses of a run that did not do its job (pcvcc.cli prints them in every command's help)
EXIT_STOPPED = 3   # the run ended with the robot stopped by a fault: tracking lost, oscillation, ...
EXIT_OFF_PATH = 4  # a run did not follow its path to run.max_err, or a robustness or campaign row did
                   # otherwise than it should (pcvcc.runs.expect)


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


POINT_RESOLUTION = 1e-6   # a micrometre: finer than any hand target or reach figure means [m]


def point_text(values: Sequence[float], resolution: float = POINT_RESOLUTION) -> str:
    """A point for a message, each coordinate rounded to `resolution` [m]: a solver's 1e-10 m of
    noise prints as 0, never as -1.0231e-10 (which would differ from machine to machine)."""
    decimals = max(0, -int(np.floor(np.log10(resolution))))
    out = []
    for v in values:
        text = f"{round(float(v) / resolution) * resolution + 0.0:.{decimals}f}".rstrip("0").rstrip(".")
        out.append("0" if text in ("", "-0") else text)
    return "[" + ", ".join(out) + "]"


def one_line(exc: BaseException) -> str:
    """An exception's text on one line (a library's may span several)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def reported_as(kind: type[PcvccError], subject: Callable[..., str]) -> Callable:
    """A decorator: any exception of the wrapped call that is not a PcvccError (a library's
    ValueError, an OSError, ...) is raised as one `kind` line, "<subject(*args)>: <type>: <text>",
    so that it reaches the user naming the file instead of as a traceback."""

    def wrap(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def call(*args, **kwargs):
            try:
                return fn(*args, **kwargs)
            except PcvccError:
                raise
            except Exception as e:
                raise kind(f"{subject(*args, **kwargs)}: {type(e).__name__}: {one_line(e)}") from e
        return call

    return wrap
