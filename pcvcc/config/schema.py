"""The one typed configuration: what a config file says, every default resolved.

Each default is written once, as the field's default here; the loader (pcvcc.config.load) reads
them from these classes. Platform and Arm are the model layer's own types (pcvcc.model).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from pcvcc.errors import ConfigError
from pcvcc.model.platform import Platform
from pcvcc.model.urdf import Arm

__all__ = ["Arm", "Config", "Gains", "Initial", "PATH_KINDS", "PathSpec", "Platform", "SOLVERS", "Target", "Task",
           "default_of"]

SOLVERS = ("tracking", "adjust")      # Eq. 27 and Eq. 37
PATH_KINDS = ("ok", "hexagon", "none")


def default_of(cls: type, name: str) -> Any:
    """The default of field `name` of dataclass `cls` (the one place it is written)."""
    f = cls.__dataclass_fields__[name]
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise KeyError(f"{cls.__name__}.{name} has no default")


@dataclass(frozen=True)
class Gains:
    """Every gain of Eqs. 14-27 for one task, named as in the paper. The four with defaults are
    shared by all tasks (the config's [gains] table); the criterion's are per task."""

    lambda1: float             # mount-point convergence gain (Eq. 14) [1/s]
    lambda2: float             # wheel-mode convergence gain (Eq. 15) [1/s]
    lambda3: float             # joint convergence gain (Eqs. 16, 17) [1/s]
    b: float                   # wheel mode: b < 0 keeps the heading, b > 0 turns on the spot [-]
    zeta: float = 1e5          # position-error feedback gain of the DNN (Eq. 27) [1/s]
    sigma: float = 1000.0      # convergence coefficient of the auxiliary state s (Eq. 26) [1/s]
    alpha: float = 10.0        # criterion weight (Eq. 21) [-]
    rho: float = 8.0           # time shift of g(t) = exp(t - rho) (Eq. 14) [s]


@dataclass(frozen=True)
class Initial:
    """The robot's state at t = 0."""

    theta_l: tuple[float, ...]   # [rad]
    theta_r: tuple[float, ...]   # [rad]
    mu: float                    # heading [rad]
    x_sl: float                  # left mount point in the world [m]
    y_sl: float
    hand_l: tuple[float, ...] = ()   # the hand target theta_l was solved for, in the arm's base frame [m]; () if given
    hand_r: tuple[float, ...] = ()


@dataclass(frozen=True)
class Target:
    """The criterion's targets: s_l's plane position and the joint angles (Eqs. 13, 16, 17)."""

    x_p: float
    y_p: float
    theta_lp: tuple[float, ...]
    theta_rp: tuple[float, ...]


@dataclass(frozen=True)
class PathSpec:
    """The desired end-effector path of a task: its kind and its shape parameters [m]."""

    kind: str
    width: float = 0.3        # "OK": letter box across [m]
    height: float = 0.2       # "OK": letter box up the board [m]
    tilt_deg: float = 45.0    # "OK": board tilt from the horizontal [deg]
    bulge: float = 0.025      # hexagon: how far the vertices stand out of the circle [-]
    yaw_deg: float = 0.0      # hexagon: plane turned about the vertical; 0 faces forward [deg]
    period: float = 0.0       # > 0: the path repeats with this period (soak runs) [s]
    scale: float = 1.0        # each hand's path, as an offset from its start, times this [-]


@dataclass(frozen=True)
class Task:
    """One of the paper's tasks with everything resolved."""

    name: str
    description: str
    solver: str
    duration: float           # [s]
    path: PathSpec
    gains: Gains
    target: Target
    initial: Initial


@dataclass(frozen=True)
class Config:
    """The whole, resolved configuration of one robot."""

    name: str
    source: str
    platform: Platform
    left: Arm
    right: Arm
    m: int
    omega_min: tuple[float, ...]
    omega_max: tuple[float, ...]
    rate_hz: float = 1000.0
    theta_min: tuple[float, ...] = ()   # joint position limits from the URDFs, left then right [rad]
    theta_max: tuple[float, ...] = ()
    kkt_floor: float = 1e-3             # KK' eigenvalue below which K counts as near singular [m^2]
    stale_periods: int = 10             # periods without a fresh measurement before the robot stops
    prerun_rate_hz: float = 100.0       # rate of the kinematic pre-run that checks a path before a run [Hz]
    prerun_max_err: float = 1e-3        # a path the pre-run follows worse than this is refused [m]
    tasks: dict[str, Task] = field(default_factory=dict)

    @property
    def n_omega(self) -> int:
        """Number of controlled velocities, 2 + 2m (wheels then joints)."""
        return 2 + 2 * self.m

    @property
    def nq(self) -> int:
        """Number of configuration entries, 5 + 2m."""
        return 5 + 2 * self.m

    @property
    def period(self) -> float:
        """Control period h [s]: the one place it is computed from the rate."""
        return 1.0 / self.rate_hz

    def task(self, name: str) -> Task:
        """The task called `name`; an unknown name lists the valid ones."""
        if name not in self.tasks:
            raise ConfigError(f"unknown task {name!r}", value=name, allowed=sorted(self.tasks))
        return self.tasks[name]

    def periods(self, task: Task | str) -> int:
        """Control periods in a task's duration: round(duration / h)."""
        task = self.task(task) if isinstance(task, str) else task
        return int(round(task.duration / self.period))

    def at_rate(self, rate_hz: float | None) -> "Config":
        """This config at another control rate. The steps are generated for one period, so another
        rate is another model, named "<name>_<rate>hz" ("sim_500hz", "sim_2500p5hz")."""
        if rate_hz is None or float(rate_hz) == self.rate_hz:
            return self
        if not (rate_hz > 0 and rate_hz < float("inf")):
            raise ConfigError(f"rate must be a positive number of Hz, got {rate_hz!r}", value=rate_hz)
        tag = repr(float(rate_hz)).removesuffix(".0").replace(".", "p").replace("+", "").replace("-", "m")
        return dataclasses.replace(self, name=f"{self.name}_{tag}hz", rate_hz=float(rate_hz))

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready view (paths as strings; a continuous joint's infinite limits as
        "inf" and "-inf", which JSON has no number for), for the resolved-config file."""

        def plain(obj: Any) -> Any:
            if isinstance(obj, Path):
                return str(obj)
            if isinstance(obj, float) and math.isinf(obj):
                return "inf" if obj > 0 else "-inf"
            if isinstance(obj, dict):
                return {k: plain(v) for k, v in obj.items()}
            if isinstance(obj, (list, tuple)):
                return [plain(v) for v in obj]
            return obj

        return plain(asdict(self))
