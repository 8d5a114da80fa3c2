"""The templates of the generated files other than CasADi's C (codegen/templates/*.in.*), and the
filters they write literals with.

One Jinja2 template per generated file, named after it as acados does (`interface.in.h` renders
<name>_interface.h). A template reads the typed contract (codegen/contract.py) by attribute, and
an attribute the contract does not have is an error naming it (StrictUndefined), never an empty
string. Rendering is deterministic: same data, same bytes.

A generated header aligns the comments of its #define lines at one column; the templates write
`#define NAME value /* comment */` as C reads, and `aligned` pads them (a template wraps its text
in `{% filter aligned(56) %}`).
"""

from __future__ import annotations

import html
import math
from functools import cache
from pathlib import Path
from typing import Any, Iterable

from xml.sax.saxutils import quoteattr

import jinja2
import numpy as np

TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"
WORD = 100  # wrap long initialisers near this column


def c_double(x: float) -> str:
    """A C double literal that reads back as exactly `x` (Python's shortest round-trip repr)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write {x!r} as a C constant")
    text = repr(x)
    return text if ("." in text or "e" in text) else text + ".0"


def c_real(x: float, single: bool) -> str:
    """A casadi_real literal: a double's (c_double), or in single precision the float nearest it
    with an f suffix (what the generated C's constants are, codegen/emit.py)."""
    if not single:
        return c_double(x)
    text = np.format_float_scientific(np.float32(x), unique=True, trim="0", exp_digits=2)
    return f"{text}f"


def c_string(text: str) -> str:
    out = text.replace("\\", "\\\\").replace('"', '\\"')
    return f'"{out}"'


def c_comment(text: str) -> str:
    """Text safe inside a C comment."""
    return text.replace("*/", "* /")


def wrap(items: Iterable[str], indent: str) -> str:
    """An initialiser's items, each followed by a comma, in lines of at most about WORD columns."""
    lines, line = [], ""
    for item in items:
        piece = item + ","
        if line and len(indent) + len(line) + 1 + len(piece) > WORD:
            lines.append(indent + line)
            line = piece
        else:
            line = f"{line} {piece}" if line else piece
    if line:
        lines.append(indent + line)
    return "\n".join(lines)


def aligned(text: str, column: int) -> str:
    """Each `#define NAME value /* comment */` line of `text` with its comment at `column`."""
    out = []
    for line in text.split("\n"):
        cut = line.find(" /* ")
        if line.startswith("#define ") and cut > 0:
            line = f"{line[:cut].rstrip(' ').ljust(column)}{line[cut:]}"
        out.append(line)
    return "\n".join(out)


@cache
def environment() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)), undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True, autoescape=False)
    env.filters.update(c_double=c_double, c_real=c_real, c_string=c_string, c_comment=c_comment, wrap=wrap,
                       aligned=aligned, ljust=lambda s, n: str(s).ljust(n), extract=lambda key, table: table[key],
                       c_name=lambda s: s.upper().replace("-", "_"),
                       format_mask=lambda key: f"(1u << PCVCC_FMU_CAT_{key})", a=quoteattr,
                       g=lambda x: f"{x:g}", chomp=lambda s: s[:-1] if s.endswith("\n") else s,
                       h=html.escape)
    return env


def render(template: str, **data: Any) -> str:
    """The text of `template` (a file of codegen/templates/) with `data`."""
    return environment().get_template(template).render(**data)
