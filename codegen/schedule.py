"""C of one SX Function in an order chosen for the registers: our emitter for the controller step.

CasADi's code generator writes an SX Function's instructions in the order of its algorithm, a
depth-first walk of the expression graph: a value shared by many outputs (a joint's sine, a
row of the Jacobian) is computed once, early, and stays live until its last consumer, far down
the file. The step keeps 85-280 such values live against the 16 FPU registers of a Cortex-M,
and the compiler, which keeps the statements in the order written, spills and reloads them.

This module writes the *same instructions* (the same operation on the same operands for every
node of CasADi's instruction list, read with `instruction_id`, `instruction_input`,
`instruction_output` and `instruction_constant`) in another order:

* a list schedule: among the instructions whose operands are computed, the next one is the one
  that adds the fewest live values (its result, less each operand whose last consumer it is),
  and among equals the first in CasADi's order, so that a value's consumers run as soon as they
  free registers, before an unrelated chain starts (continuing the most recently computed value
  instead, a depth-first tie-break, was measured worse: 6613 against 6302 M7 instructions);
* inputs and constants are not locals: each use reads `arg[i][j]` or writes the literal, which
  the compiler loads when it needs it instead of holding it in a register (or a stack slot)
  from the top of the function;
* locals are reused by liveness (a local is free again after its value's last use).

Every operation is written as CasADi writes it (`(a+b)`, `casadi_sq(a)`, `(a?b:0)`, ...), and C
rounds each statement to casadi_real (FLT_EVAL_METHOD 0, no contraction: firmware_sim/flags.mk),
so the outputs are bit-identical to CasADi's C: tests/codegen/test_schedule.py checks random
graphs with every operation of the step, and the generated step, bit for bit against it.
The text produced is the body of CasADi's own function (same signature, work sizes and ports),
so the runtime calls it unchanged.
"""

from __future__ import annotations

import heapq
import math
import re
from dataclasses import dataclass, field

import casadi as ca

from pcvcc.errors import BuildError

# How CasADi's C writes each operation (casadi_math.hpp's `print`): the same text here, so that
# the same helpers and the same <math.h> calls compute each value.
_BINARY = {
    ca.OP_ADD: "({0}+{1})", ca.OP_SUB: "({0}-{1})", ca.OP_MUL: "({0}*{1})", ca.OP_DIV: "({0}/{1})",
    ca.OP_POW: "pow({0},{1})", ca.OP_CONSTPOW: "pow({0},{1})", ca.OP_LT: "({0}<{1})", ca.OP_LE: "({0}<={1})",
    ca.OP_EQ: "({0}=={1})", ca.OP_NE: "({0}!={1})", ca.OP_AND: "({0}&&{1})", ca.OP_OR: "({0}||{1})",
    ca.OP_FMIN: "casadi_fmin({0},{1})", ca.OP_FMAX: "casadi_fmax({0},{1})", ca.OP_ATAN2: "atan2({0},{1})",
    ca.OP_IF_ELSE_ZERO: "({0}?{1}:0)", ca.OP_COPYSIGN: "copysign({0},{1})", ca.OP_FMOD: "fmod({0},{1})",
    ca.OP_HYPOT: "casadi_hypot({0},{1})",
}
_UNARY = {
    ca.OP_NEG: "(- {0})", ca.OP_NOT: "(!{0})", ca.OP_SQ: "casadi_sq({0})",
    ca.OP_TWICE: "(2.*{0})", ca.OP_INV: "(1./{0})", ca.OP_FABS: "casadi_fabs({0})", ca.OP_SIGN: "casadi_sign({0})",
    ca.OP_SQRT: "sqrt({0})", ca.OP_EXP: "exp({0})", ca.OP_LOG: "log({0})", ca.OP_SIN: "sin({0})",
    ca.OP_COS: "cos({0})", ca.OP_TAN: "tan({0})", ca.OP_ASIN: "asin({0})", ca.OP_ACOS: "acos({0})",
    ca.OP_ATAN: "atan({0})", ca.OP_SINH: "sinh({0})", ca.OP_COSH: "cosh({0})", ca.OP_TANH: "tanh({0})",
    ca.OP_FLOOR: "floor({0})", ca.OP_CEIL: "ceil({0})", ca.OP_ERF: "erf({0})", ca.OP_EXPM1: "casadi_expm1({0})",
    ca.OP_LOG1P: "casadi_log1p({0})",
}
_LEAVES = (ca.OP_INPUT, ca.OP_CONST, ca.OP_OUTPUT)
OP_NAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}


@dataclass
class Node:
    """One instruction: an operation on earlier nodes (or a leaf: an input entry, a constant)."""

    op: int
    operands: tuple[int, ...] = ()
    text: str = ""                 # a leaf's C text: "arg[7][12]" or a literal
    output: tuple[int, int] | None = None  # an output write's (port, entry)
    consumers: list[int] = field(default_factory=list)

    @property
    def leaf(self) -> bool:
        return self.op in (ca.OP_INPUT, ca.OP_CONST)


def literal(value: float) -> str:
    """A double literal that reads back as `value` exactly (the float rewrite of emit.py then
    takes it to the nearest float, as it does CasADi's); CasADi's own names for inf and NaN,
    which its C defines when a function uses them."""
    if not math.isfinite(value):  # cast: INFINITY and NAN are floats, CasADi assigns them alone
        return "((casadi_real)casadi_nan)" if math.isnan(value) else \
            f"({'-' if value < 0 else ''}(casadi_real)casadi_inf)"
    text = repr(float(value))
    return f"({text})" if text.startswith("-") else text


def graph(f: ca.Function) -> list[Node]:
    """CasADi's instruction list of `f` as nodes, its work slots resolved to the nodes defining them.

    Raises:
        BuildError: `f` is not an SX Function, or has an operation this emitter does not write.
    """
    if not f.is_a("SXFunction"):
        raise BuildError(f"{f.name()}: the emitter takes SX Functions", value=f.name())
    nodes: list[Node] = []
    slot: dict[int, int] = {}
    for k in range(f.n_instructions()):
        op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            node = Node(op, text=f"arg[{ins[0]}][{ins[1]}]")
        elif op == ca.OP_CONST:
            node = Node(op, text=literal(f.instruction_constant(k)))
        elif op == ca.OP_OUTPUT:
            node = Node(op, operands=(slot[ins[0]],), output=(outs[0], outs[1]))
        elif op in _BINARY:
            node = Node(op, operands=(slot[ins[0]], slot[ins[1]]))
        elif op in _UNARY:
            node = Node(op, operands=(slot[ins[0]],))
        else:
            raise BuildError(f"{f.name()}: operation {OP_NAMES.get(op, op)} is not written by the emitter", value=op)
        index = len(nodes)
        nodes.append(node)
        for u in set(node.operands):
            nodes[u].consumers.append(index)
        if op != ca.OP_OUTPUT:
            slot[outs[0]] = index
    return nodes


def list_schedule(nodes: list[Node]) -> list[int]:
    """The order to compute the non-leaf nodes in (outputs included): greedy on register pressure.

    The key of a ready node: how many live values it adds (one for its result, less one for
    each operand whose last consumer it is), then CasADi's own order. A node's key changes only
    when one of its operands loses a consumer, so it is pushed again then (a lazy heap).
    """
    remaining = {i: len(n.consumers) for i, n in enumerate(nodes) if not n.leaf}
    waiting = {i: sum(1 for u in set(n.operands) if not nodes[u].leaf)
               for i, n in enumerate(nodes) if not n.leaf}
    position: dict[int, int] = {}
    version = dict.fromkeys(waiting, 0)

    def key(i: int) -> tuple[int, int]:
        n = nodes[i]
        inner = [u for u in set(n.operands) if not nodes[u].leaf]
        freed = sum(1 for u in inner if remaining[u] == 1)
        return (int(bool(n.consumers)) - freed, i)

    heap: list[tuple[tuple[int, int], int, int]] = []

    def push(i: int) -> None:
        version[i] += 1
        heapq.heappush(heap, (key(i), version[i], i))

    for i, w in waiting.items():
        if w == 0:
            push(i)
    order: list[int] = []
    while heap:
        _, ver, i = heapq.heappop(heap)
        if ver != version[i] or i in position:
            continue
        position[i] = len(order)
        order.append(i)
        touched = set()
        for u in set(nodes[i].operands):
            if nodes[u].leaf:
                continue
            remaining[u] -= 1
            touched.update(c for c in nodes[u].consumers if c not in position and waiting[c] == 0)
        for c in nodes[i].consumers:
            waiting[c] -= 1
            if waiting[c] == 0:
                touched.add(c)
        for c in touched:
            push(c)
    if len(order) != len(waiting):
        raise BuildError("the instruction graph has a cycle", value=len(order))
    return order


def body(f: ca.Function, order: list[int] | None = None) -> str:
    """The statements of `f`'s C function in the list schedule (or `order`): locals declared
    once, each reused once its value is dead, inputs and constants written at their uses."""
    nodes = graph(f)
    order = list_schedule(nodes) if order is None else order
    remaining = {i: len(n.consumers) for i, n in enumerate(nodes) if not n.leaf}
    free: list[int] = []
    local: dict[int, int] = {}
    n_locals = 0
    lines = []
    def take() -> int:
        nonlocal n_locals
        if free:
            return heapq.heappop(free)
        n_locals += 1
        return n_locals - 1

    for i in order:
        n = nodes[i]
        args = [nodes[u].text if nodes[u].leaf else f"a{local[u]}" for u in n.operands]
        if n.operands and all(nodes[u].op == ca.OP_CONST for u in n.operands):
            # constants only: through a local, as CasADi writes them; a call on literals is folded
            # by the compiler at full precision, where CasADi's C calls libm (1 ulp apart)
            slots = [take() for _ in n.operands]
            lines += [f"  a{k}={a};" for k, a in zip(slots, args)]
            args = [f"a{k}" for k in slots]
            for k in slots:
                heapq.heappush(free, k)
        for u in set(n.operands):
            if not nodes[u].leaf:
                remaining[u] -= 1
                if remaining[u] == 0:
                    heapq.heappush(free, local.pop(u))
        if n.op == ca.OP_OUTPUT:
            lines.append(f"  res[{n.output[0]}][{n.output[1]}]={args[0]};")
            continue
        expr = (_BINARY.get(n.op) or _UNARY[n.op]).format(*args)
        if not n.consumers:
            continue  # a value nothing reads (CasADi writes it; it changes no output)
        slot = take()
        local[i] = slot
        lines.append(f"  a{slot}={expr};")
    names = [f"a{k}" for k in range(n_locals)]
    decls = [f"  casadi_real {', '.join(names[k:k + 12])};" for k in range(0, len(names), 12)]
    return "\n".join(decls + lines + ["  return 0;"])


# CasADi's C of one function: its comment line, its static definition, its body, its closing brace
FUNCTION_PATTERN = r"(/\* {name}:\(.*?\*/\nstatic int (casadi_f\d+)\(const casadi_real\*\* arg, casadi_real\*\* res, " \
            r"casadi_int\* iw, casadi_real\* w, int mem\) \{{\n)(.*?)(\n\}}\n)"


def replace_body(c_text: str, f: ca.Function) -> str:
    """CasADi's C of a file with `f`'s function body written by this emitter instead.

    Raises:
        BuildError: `f`'s function is not found in the text as CasADi writes it.
    """
    pattern = re.compile(FUNCTION_PATTERN.format(name=re.escape(f.name())), re.DOTALL)
    matches = pattern.findall(c_text)
    if len(matches) != 1:
        raise BuildError(f"CasADi's C of {f.name()} not found (another CasADi version?)", value=f.name())
    return pattern.sub(lambda m: m.group(1) + body(f) + m.group(4), c_text, count=1)
