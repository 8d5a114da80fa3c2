"""Load a built model's shared library and call its generated functions from Python (ctypes).

casadi.external cannot load this code: it is generated with `int` for casadi_int, while the
CasADi library uses 64-bit integers. The loader reads each function's interface from the
library itself (n_in, sparsity_in, work), so it needs nothing else.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Sequence

import numpy as np

from pcvcc.errors import BuildError

_REAL_P = ctypes.POINTER(ctypes.c_double)
_INT_P = ctypes.POINTER(ctypes.c_int)


def load_library(path: Path | str) -> ctypes.CDLL:
    """Open a shared library built by `pcvcc build`.

    Raises:
        BuildError: the file is missing or not loadable.
    """
    path = Path(path).resolve()
    if not path.is_file():
        raise BuildError(f"no shared library at {path}: run `pcvcc build` first", value=str(path))
    try:
        return ctypes.CDLL(str(path))
    except OSError as exc:
        raise BuildError(f"cannot load {path}: {exc}", value=str(path)) from exc


class CompiledFunction:
    """One generated function, called with array-likes; returns one 1-D array per output.

    Args:
        lib: the loaded library.
        name: the function's C name, e.g. "sim_step_tracking".
    """

    def __init__(self, lib: ctypes.CDLL, name: str):
        try:
            self._fn = getattr(lib, name)
            n_in, n_out = getattr(lib, f"{name}_n_in"), getattr(lib, f"{name}_n_out")
            sp_in, sp_out = getattr(lib, f"{name}_sparsity_in"), getattr(lib, f"{name}_sparsity_out")
            work = getattr(lib, f"{name}_work")
        except AttributeError as exc:
            raise BuildError(f"the library has no generated function {name!r}", value=name) from exc
        self.name = name
        self._fn.restype = ctypes.c_int
        self._fn.argtypes = [ctypes.POINTER(_REAL_P), ctypes.POINTER(_REAL_P), _INT_P, _REAL_P, ctypes.c_int]
        for f in (n_in, n_out):
            f.restype = ctypes.c_int
        for f in (sp_in, sp_out):
            f.restype, f.argtypes = _INT_P, [ctypes.c_int]
        self.sizes_in = [self._dense_size(sp_in(i), "input", i) for i in range(n_in())]
        self.sizes_out = [self._dense_size(sp_out(i), "output", i) for i in range(n_out())]
        sz = [ctypes.c_int() for _ in range(4)]
        work(*[ctypes.byref(v) for v in sz])
        self.sz_arg, self.sz_res, self.sz_iw, self.sz_w = (v.value for v in sz)
        self._iw = (ctypes.c_int * max(1, self.sz_iw))()
        self._w = (ctypes.c_double * max(1, self.sz_w))()

    def _dense_size(self, sp: ctypes.POINTER(ctypes.c_int), kind: str, i: int) -> int:
        nrow, ncol, dense = sp[0], sp[1], sp[2]
        # CasADi's compact sparsity: (nrow, ncol, 1) marks a dense matrix
        if not dense == 1:
            raise BuildError(f"{self.name}: {kind} {i} is sparse; the generator emits dense ports only")
        return nrow * ncol

    def __call__(self, *args: Sequence[float] | float) -> list[np.ndarray]:
        if len(args) != len(self.sizes_in):
            raise TypeError(f"{self.name} takes {len(self.sizes_in)} inputs, got {len(args)}")
        ins = []
        for i, (a, n) in enumerate(zip(args, self.sizes_in)):
            v = np.ascontiguousarray(np.asarray(a, dtype=float).ravel())
            if v.size != n:
                raise ValueError(f"{self.name}: input {i} needs {n} values, got {v.size}")
            ins.append(v)
        outs = [np.empty(n) for n in self.sizes_out]
        arg = (_REAL_P * max(1, self.sz_arg))(*[v.ctypes.data_as(_REAL_P) for v in ins])
        res = (_REAL_P * max(1, self.sz_res))(*[v.ctypes.data_as(_REAL_P) for v in outs])
        status = self._fn(arg, res, self._iw, self._w, 0)
        if status != 0:
            raise BuildError(f"{self.name} returned {status}")
        return outs
