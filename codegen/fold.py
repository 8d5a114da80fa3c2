"""Entries of an input folded into constants of an SX Function, at the precision of its C.

The fixed-geometry build (pcvcc.controller.robot_entries) substitutes the robot's entries of p
by their values. `casadi.substitute` would do it, but CasADi then computes every operation whose
operands became constants in double, a chain of them without rounding in between: the C of a
float build computes each in float, rounding each result (a first measurement: with the task's
gains folded too, the Cortex-M4F's outputs differed). So the substitution here walks the
Function's instruction list itself:

* an operation whose operands are all known values, and whose result IEEE 754 defines exactly
  (+ - * /, sqrt, negation, comparisons, fmin/fmax as emit.py writes them, floor ...), becomes its
  value computed at the build's precision (numpy's float32 or float64: each result rounded as the
  C rounds it);
* one whose result is the maths library's (sin, exp, pow ...) stays an operation, on the
  expressions of the generic graph, so that the target's library computes it as before;
* an operation with one known operand that makes it an identity or 0 (x*1, x/1, x+(-0), x-0,
  x*0, a select on a known condition) is the other operand or 0: what folding buys, with what
  the first two rules fold (x+(+0) and 0-x stay: they are +0 where x is -0 and +0, which the
  reduced forms would not be);
* every other operation stays, on the new operands.

CasADi's own simplifications are off while the new graph is built: besides the identities they
reassociate ((c1*x)*c2 becomes (c1*c2)*x, the product of constants in double), which is not the
generic step's rounding.

The result equals the generic Function on every input whose folded entries hold the values, bit
for bit but for the sign of a zero and a non-finite x multiplied by a folded 0 (IEEE gives -0 for
-3*0, +0 for -0 + 0, NaN for NaN*0; the fold gives 0, 0 and 0): tests/codegen/test_fixed_geometry.py
checks the step on the recorded states, and random graphs compiled in float.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from pcvcc.errors import BuildError

_DTYPES = {"double": np.float64, "float": np.float32}
_FLT_MAX = float(np.finfo(np.float32).max)
_DBL_MAX = float(np.finfo(np.float64).max)


def _fmin(x, y):
    return x if not (y < x) else y   # emit.py's casadi_fmin: `!(y < x) ? x : y`


def _fmax(x, y):
    return x if not (y > x) else y


def _flag(b) -> float:
    return 1.0 if b else 0.0


# the operations IEEE 754 (and C99 for the helpers as emit.py writes them) define exactly: their
# result at a precision is the same from numpy as from the target's C
_EXACT_BINARY = {
    ca.OP_ADD: lambda x, y: x + y, ca.OP_SUB: lambda x, y: x - y, ca.OP_MUL: lambda x, y: x * y,
    ca.OP_DIV: lambda x, y: x / y, ca.OP_LT: lambda x, y: _flag(x < y), ca.OP_LE: lambda x, y: _flag(x <= y),
    ca.OP_EQ: lambda x, y: _flag(x == y), ca.OP_NE: lambda x, y: _flag(x != y),
    ca.OP_AND: lambda x, y: _flag(x != 0 and y != 0), ca.OP_OR: lambda x, y: _flag(x != 0 or y != 0),
    ca.OP_FMIN: _fmin, ca.OP_FMAX: _fmax, ca.OP_IF_ELSE_ZERO: lambda x, y: y if x != 0 else 0.0,
    ca.OP_COPYSIGN: np.copysign, ca.OP_FMOD: np.fmod,
}
_EXACT_UNARY = {
    ca.OP_NEG: lambda x: -x, ca.OP_NOT: lambda x: _flag(x == 0), ca.OP_SQ: lambda x: x * x,
    ca.OP_TWICE: lambda x: 2 * x, ca.OP_INV: lambda x: 1 / x, ca.OP_FABS: abs, ca.OP_SQRT: np.sqrt,
    ca.OP_FLOOR: np.floor, ca.OP_CEIL: np.ceil,
    ca.OP_SIGN: lambda x: -1.0 if x < 0 else (1.0 if x > 0 else x),
}
_BINARY_OPS = set(_EXACT_BINARY) | {ca.OP_POW, ca.OP_CONSTPOW, ca.OP_ATAN2, ca.OP_HYPOT}
_UNARY_OPS = set(_EXACT_UNARY) | {ca.OP_EXP, ca.OP_LOG, ca.OP_SIN, ca.OP_COS, ca.OP_TAN, ca.OP_ASIN, ca.OP_ACOS,
                                  ca.OP_ATAN, ca.OP_SINH, ca.OP_COSH, ca.OP_TANH, ca.OP_ERF, ca.OP_EXPM1,
                                  ca.OP_LOG1P}


def constant_at(value: float, precision: str) -> float:
    """A constant of the graph as the C of `precision` holds it: in float the nearest float,
    DBL_MAX (the step's finiteness limit) FLT_MAX, as emit.firmware_c writes it."""
    if precision == "double":
        return float(value)
    if abs(value) == _DBL_MAX:
        return math.copysign(_FLT_MAX, value)
    return float(np.float32(value))


class _Value:
    """A slot of the walk: `known` (a value at the precision) or None, the folded expression
    `sx`, and the generic graph's expression of it `generic`."""

    __slots__ = ("known", "sx", "generic")

    def __init__(self, known, sx, generic):
        self.known, self.sx, self.generic = known, sx, generic


def _negative_zero(k) -> bool:
    """Whether a known value is -0 (the zero that adds to any x, -0 included, exactly)."""
    return k is not None and k == 0 and math.copysign(1.0, k) < 0


def _identity(op: int, a: _Value, b: _Value | None) -> _Value | None:
    """What an operation with one known operand reduces to, if anything: the other operand or 0
    (the same value, but the sign of a zero where noted: IEEE's -3*0 is -0 and
    NaN * 0 is NaN). None: the operation stays."""
    ka, kb = a.known, b.known if b is not None else None
    zero = _Value(0.0, ca.SX(0.0), None)
    if op == ca.OP_MUL:
        if ka == 1 or kb == 1:
            return b if ka == 1 else a
        if ka == 0 or kb == 0:
            return zero
    elif op == ca.OP_DIV and kb == 1:
        return a
    elif op == ca.OP_ADD and (_negative_zero(ka) or _negative_zero(kb)):
        return b if _negative_zero(ka) else a   # x + (-0) is x for every x; x + (+0) is +0 for x = -0
    elif op == ca.OP_SUB and kb == 0 and not _negative_zero(kb):
        return a   # x - (+0) is x for every x
    elif op == ca.OP_IF_ELSE_ZERO and (ka is not None or kb == 0):
        return b if ka is not None and ka != 0 else zero   # C's (c?y:0)
    return None


def _apply(op: int, operands: list[_Value], precision: str) -> _Value:
    """One operation of the walk (see the module docstring)."""
    dtype = _DTYPES[precision]
    generic = [v.generic for v in operands]
    gen = ca.SX.unary(op, *generic) if len(operands) == 1 else ca.SX.binary(op, *generic)
    exact = _EXACT_UNARY if len(operands) == 1 else _EXACT_BINARY
    if all(v.known is not None for v in operands):
        if op in exact:
            with np.errstate(all="ignore"):
                value = float(dtype(exact[op](*[dtype(v.known) for v in operands])))
            return _Value(value, ca.SX(value), gen)
        # the maths library's result: computed by the target, from the generic expressions
        return _Value(None, gen, gen)
    same = _identity(op, operands[0], operands[1] if len(operands) == 2 else None)
    if same is not None:
        return _Value(same.known, same.sx, gen)
    sx = [v.sx for v in operands]
    return _Value(None, ca.SX.unary(op, *sx) if len(operands) == 1 else ca.SX.binary(op, *sx), gen)


def fold(f: ca.Function, port: str, values: dict[int, float], precision: str, name: str) -> ca.Function:
    """`f` with entries `values` (entry -> value) of its input `port` folded in, named `name`.

    Its inputs are `f`'s (the folded entries are read no more); its outputs are dense.

    Raises:
        BuildError: `f` is not an SX Function, or has an operation the walk does not know.
    """
    if not f.is_a("SXFunction"):
        raise BuildError(f"{f.name()}: folding takes SX Functions", value=f.name())
    # CasADi's own simplifications off while the graph is built: they would reassociate
    # (c1*x)*c2 into (c1*c2)*x, computed in double; the exact ones are _identity's
    simplify = ca.GlobalOptions.getSimplificationOnTheFly()
    ca.GlobalOptions.setSimplificationOnTheFly(False)
    try:
        return _fold(f, f.index_in(port), values, precision, name)
    finally:
        ca.GlobalOptions.setSimplificationOnTheFly(simplify)


def _fold(f: ca.Function, at: int, values: dict[int, float], precision: str, name: str) -> ca.Function:
    dtype = _DTYPES[precision]
    ins = f.sx_in()
    outs = [[None] * f.nnz_out(i) for i in range(f.n_out())]
    slot: dict[int, _Value] = {}
    for k in range(f.n_instructions()):
        op, args, res = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            sym = ins[args[0]].nz[args[1]]
            known = values.get(args[1]) if args[0] == at else None
            if known is not None:
                known = float(dtype(known))
            value = _Value(None, sym, sym) if known is None else _Value(known, ca.SX(known), sym)
        elif op == ca.OP_CONST:
            c = f.instruction_constant(k)
            value = _Value(constant_at(c, precision), ca.SX(c), ca.SX(c))
        elif op == ca.OP_OUTPUT:
            outs[res[0]][res[1]] = slot[args[0]].sx
            continue
        elif op in _BINARY_OPS:
            value = _apply(op, [slot[args[0]], slot[args[1]]], precision)
        elif op in _UNARY_OPS:
            value = _apply(op, [slot[args[0]]], precision)
        else:
            raise BuildError(f"{f.name()}: operation {op} is not known to the fold", value=op)
        slot[res[0]] = value
    columns = []
    for i, entries in enumerate(outs):
        sp = f.sparsity_out(i)
        out = ca.SX(sp, ca.vertcat(*entries) if entries else ca.SX(0, 1))
        columns.append(ca.densify(out))
    return ca.Function(name, ins, columns, f.name_in(), f.name_out(), {"cse": True})
