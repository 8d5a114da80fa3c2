"""The controller's parameter vector: every gain, b, the targets and the bounds, in one layout.

The step takes them as one input vector so that tuning needs no regeneration. The layout is
defined here once; the generated header, the FMU's variables and the Python backend all read it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.config.schema import Config, Task
from pcvcc.tasks.schemes import SCHEMES

# name, size ("m" = joints of one arm, "n" = 2 + 2m controlled velocities), unit, description
_FIELDS: tuple[tuple[str, str, str, str], ...] = (
    ("zeta", "1", "1/s", "position-error feedback gain of the DNN (Eq. 27)"),
    ("sigma", "1", "1/s", "convergence coefficient of the auxiliary state s (Eq. 26)"),
    ("alpha", "1", "1", "criterion weight (Eq. 21); 0 gives the min-norm baseline"),
    ("rho", "1", "s", "time shift of g(t) = exp(t - rho) (Eq. 14)"),
    ("lambda1", "1", "1/s", "mount-point convergence gain (Eq. 14)"),
    ("lambda2", "1", "1/s", "wheel-mode convergence gain (Eq. 15)"),
    ("lambda3", "1", "1/s", "joint convergence gain (Eqs. 16, 17)"),
    ("b", "1", "1", "wheel mode: b < 0 keeps the heading, b > 0 turns on the spot (Eq. 15)"),
    ("x_p", "1", "m", "target x of the left mount point s_l (Eq. 13)"),
    ("y_p", "1", "m", "target y of the left mount point s_l (Eq. 13)"),
    ("theta_lp", "m", "rad", "target joint angles of the left arm (Eq. 16)"),
    ("theta_rp", "m", "rad", "target joint angles of the right arm (Eq. 17)"),
    ("omega_min", "n", "rad/s", "lower velocity bounds, wheels then joints (Eq. 12)"),
    ("omega_max", "n", "rad/s", "upper velocity bounds, wheels then joints (Eq. 12)"),
    ("theta_min", "2m", "rad", "joint position limits (URDF), left arm then right arm"),
    ("theta_max", "2m", "rad", "joint position limits (URDF), left arm then right arm"),
    ("kkt_floor", "1", "m2", "KK' eigenvalue below which K counts as near singular (damped solve)"),
    ("stale_periods", "1", "1", "periods without a fresh measurement before the robot stops"),
)


def scalar_names(fields) -> list[str]:
    """One name per entry of a vector laid out as (name, size) fields, FMI structured style:
    `zeta`, `theta_lp[1]` (1-based). The FMU's variables and the Python backends use it."""
    return [name if size == 1 else f"{name}[{i + 1}]" for name, size in fields for i in range(size)]


@dataclass(frozen=True)
class ParamField:
    name: str
    offset: int
    size: int
    unit: str
    description: str


@dataclass(frozen=True)
class ParamLayout:
    """Where each named parameter sits in the vector p."""

    fields: tuple[ParamField, ...]

    @classmethod
    def for_arms(cls, m: int) -> "ParamLayout":
        sizes = {"1": 1, "m": m, "2m": 2 * m, "n": 2 + 2 * m}
        out, offset = [], 0
        for name, size, unit, desc in _FIELDS:
            out.append(ParamField(name, offset, sizes[size], unit, desc))
            offset += sizes[size]
        return cls(tuple(out))

    @property
    def size(self) -> int:
        return sum(f.size for f in self.fields)

    def field(self, name: str) -> ParamField:
        return next(f for f in self.fields if f.name == name)

    def scalar_names(self) -> list[str]:
        """One name per entry of p, FMI structured style: `theta_lp[1]` (1-based)."""
        return scalar_names((f.name, f.size) for f in self.fields)

    def unpack(self, p: ca.SX) -> dict[str, ca.SX]:
        """The named slices of the symbolic parameter vector."""
        return {f.name: p[f.offset:f.offset + f.size] for f in self.fields}

    def pack(self, values: dict[str, float | np.ndarray]) -> np.ndarray:
        p = np.empty(self.size)
        for f in self.fields:
            v = np.atleast_1d(np.asarray(values[f.name], dtype=float))
            if v.size != f.size:
                raise ValueError(f"parameter {f.name} needs {f.size} values, got {v.size}")
            p[f.offset:f.offset + f.size] = v
        return p


# A continuous joint has no position limits (theta_min/theta_max = -+inf in the config), but the
# step treats a parameter vector that is not finite as a fault. So p carries them as
# -+UNBOUNDED_LIMIT: finite, and so far out that the step's joint-limit cut (limit - theta) / h
# never binds (the cut's ends are clamped into the velocity bounds anyway).
UNBOUNDED_LIMIT = 1e300  # [rad]


def task_parameters(config: Config, task: Task, *, scheme: str = "pcvcc") -> np.ndarray:
    """The parameter vector of `task`; scheme "min-norm" sets alpha = 0 (kappa = 0)."""
    if scheme not in SCHEMES:
        raise ValueError(f"unknown scheme {scheme!r} (allowed: {', '.join(SCHEMES)})")
    g, tg = task.gains, task.target
    values = dict(
        zeta=g.zeta, sigma=g.sigma, alpha=0.0 if scheme == "min-norm" else g.alpha, rho=g.rho,
        lambda1=g.lambda1, lambda2=g.lambda2, lambda3=g.lambda3, b=g.b, x_p=tg.x_p, y_p=tg.y_p,
        theta_lp=tg.theta_lp, theta_rp=tg.theta_rp,
        omega_min=config.omega_min, omega_max=config.omega_max,
        theta_min=np.maximum(config.theta_min, -UNBOUNDED_LIMIT),
        theta_max=np.minimum(config.theta_max, UNBOUNDED_LIMIT),
        kkt_floor=config.kkt_floor, stale_periods=float(config.stale_periods))
    return ParamLayout.for_arms(config.m).pack(values)
