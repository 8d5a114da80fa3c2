"""The C body of a path that looks its segment up in a table (pcvcc.tasks.segments.own_path).

The path is an MX Function: t -> casadi_low(knots, t) -> that segment's row of the table -> the
segment Function (SX) -> r_p, r_p', r_p''. CasADi's C of it computes the row's indices in
floating point, copies the row entry by entry with a bounds check, calls the segment Function
into its work array and copies the three outputs out: 611 instructions per call for the
900-segment recording (callgrind), 262 with the body written here, which does what CasADi's
evaluation does, with the same functions, and none of the copies:

* the search is CasADi's own casadi_low with the grid, size and lookup mode CasADi's C passes it
  (the Python backend's evaluation runs the same template), on the constant grid itself;
* the row is the table's address plus width times the index: casadi_low returns an index in
  [0, rows - 1], so the row lies in the table (checked here against the table's size);
* the segment Function (CasADi's C) reads t and the row and writes the caller's outputs.

The values are the segment Function's on the same row, so the C equals CasADi's evaluation
bit for bit (tests/tasks/test_own_paths.py and tests/codegen/test_path_lookup.py: at every
knot, an ulp either side and between). Constants
and helpers that only CasADi's body used are dropped (the firmware flags refuse unused ones).
"""

from __future__ import annotations

import re

import casadi as ca

from pcvcc.codegen.schedule import FUNCTION_PATTERN
from pcvcc.errors import BuildError


def has_lookup(f: ca.Function) -> bool:
    """Whether `f` is an MX Function with a table lookup (CasADi's low): a path of the user's
    own, which cannot be expanded to SX and whose body this module writes."""
    return f.is_a("MXFunction") and any(f.instruction_id(k) == ca.OP_LOW for k in range(f.n_instructions()))


# CasADi's C of the lookup (casadi_low into a slot), of the row's read and of the segment's call
_LOW = re.compile(r"casadi_low\(\*cr, (w\w+), (\d+), (\d)\);")
_GATHER = re.compile(r"i>=0 && i<(\d+) \? (w\w+)\[i\] : casadi_nan;")
_CALL = re.compile(r"if \((casadi_f\d+)\(arg1, res1, iw, w, 0\)\) return 1;")
_CONSTANT = re.compile(r"^static const casadi_real (casadi_c\d+)\[\d+\] =.*?;\n", re.MULTILINE | re.DOTALL)
# a static helper, one line (`{ return x*x;}`) or to its closing brace at the start of a line
_HELPER = re.compile(r"^static (?:casadi_real|casadi_int|void) (casadi_\w+)\((?:[^\n]*\}\n|.*?\n\}\n)",
                     re.MULTILINE | re.DOTALL)


def _one(pattern: re.Pattern | str, text: str, what: str, name: str) -> re.Match:
    found = list(re.finditer(pattern, text))
    if len(found) != 1:
        raise BuildError(f"{name}: {len(found)} {what} in CasADi's C of the path, expected one "
                         "(another CasADi version?)", value=name)
    return found[0]


def _constant(slot: str, size: int, body: str, name: str) -> str:
    """The constant CasADi's body puts into `slot` (by reference, or copied when it is small)."""
    ref = (re.findall(rf"\b{slot} = (casadi_c\d+);", body)
           + re.findall(rf"casadi_copy\((casadi_c\d+), {size}, {slot}\);", body))
    if len(ref) != 1:
        raise BuildError(f"{name}: CasADi's C of the path sets {slot} {len(ref)} times, expected once "
                         "(another CasADi version?)", value=name)
    return ref[0]


def lookup_body(casadi_body: str, name: str, width: int) -> str:
    """Our body for CasADi's body of path `name` whose table rows are `width` wide."""
    low = _one(_LOW, casadi_body, "table lookups", name)
    ng, mode = int(low.group(2)), low.group(3)
    grid = _constant(low.group(1), ng, casadi_body, name)
    gather = _one(_GATHER, casadi_body, "row reads", name)
    table_size = int(gather.group(1))
    table = _constant(gather.group(2), table_size, casadi_body, name)
    segment = _one(_CALL, casadi_body, "segment calls", name).group(1)
    if table_size != (ng - 1) * width:
        raise BuildError(f"{name}: the table ({table_size} entries) is not {ng - 1} rows of {width} "
                         f"(one per interval of the {ng}-knot grid)", value=name)
    return "\n".join([
        "  /* the segment t is in (CasADi's casadi_low, as CasADi's evaluation finds it) and its row of",
        "     the table, by address; the segment function writes the outputs */",
        "  const casadi_real *seg_arg[2];",
        "  casadi_real t = arg[0] ? arg[0][0] : 0;",
        "  seg_arg[0] = &t;",
        f"  seg_arg[1] = {table} + {width} * casadi_low(t, {grid}, {ng}, {mode});",
        f"  return {segment}(seg_arg, res, iw, w, 0);"])


def drop_unused(c_text: str) -> str:
    """The text without the constants and static helpers nothing else names any more."""
    for pattern in (_CONSTANT, _HELPER):
        for m in list(pattern.finditer(c_text)):
            uses = len(re.findall(rf"\b{m.group(1)}\b", c_text))
            # its definition and its #define line (CASADI_PREFIX) are all that name it
            if uses <= 1 + len(re.findall(rf"^#define {m.group(1)}\b", c_text, re.MULTILINE)):
                c_text = c_text.replace(m.group(0), "", 1)
    return c_text


def replace_lookup_body(c_text: str, f: ca.Function) -> str:
    """CasADi's C of a file with path `f`'s body written by lookup_body.

    Raises:
        BuildError: `f`'s function, its lookup, row read or segment call is not found as CasADi
            writes them.
    """
    segments = [f.instruction_MX(k).which_function() for k in range(f.n_instructions())
                if f.instruction_id(k) == ca.OP_CALL]
    if len(segments) != 1:
        raise BuildError(f"{f.name()}: a path with a lookup calls one segment function, not {len(segments)}",
                         value=f.name())
    pattern = re.compile(FUNCTION_PATTERN.format(name=re.escape(f.name())), re.DOTALL)
    matches = pattern.findall(c_text)
    if len(matches) != 1:
        raise BuildError(f"CasADi's C of {f.name()} not found (another CasADi version?)", value=f.name())
    width = segments[0].nnz_in(1)
    return pattern.sub(lambda m: m.group(1) + lookup_body(m.group(3), f.name(), width) + m.group(4), c_text, count=1)
