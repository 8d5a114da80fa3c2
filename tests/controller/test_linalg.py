"""The step's small helpers on 0/1 flags (pcvcc.controller.linalg): exact for every combination."""

from __future__ import annotations

import itertools

import casadi as ca

from pcvcc.controller import linalg


def test_any_of_is_the_logical_or_exactly_0_or_1():
    x = ca.SX.sym("x", 3)
    f = ca.Function("any", [x], [linalg.any_of([x[0], x[1], x[2]]), linalg.any_of([x[0]])])
    for flags in itertools.product((0.0, 1.0), repeat=3):
        either, first = (float(v) for v in f(ca.DM(flags)))
        assert either == (1.0 if any(flags) else 0.0)
        assert first == flags[0]
