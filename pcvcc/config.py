"""The one typed configuration: robot geometry, arms, bounds, gains and tasks, loaded from TOML.

Every parameter of the maths comes from here. `load_config` reads a TOML file (following an
`extends` chain), checks every field in one pass before anything else runs, and returns frozen
dataclasses with every default resolved, so that downstream code never sees a partial config.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from . import model as _model_package
from .errors import ConfigError

PACKAGE_PREFIX = "pcvcc:"
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
# model/ is installed as pcvcc.model; ask the package where it is (editable or not)
URDF_DIR = Path(_model_package.__file__).resolve().parent / "urdf"
DEFAULT_CONFIG = "pcvcc:sim.toml"

SOLVERS = ("tracking", "adjust")
PATH_KINDS = ("ok", "hexagon", "none")


@dataclass(frozen=True)
class Platform:
    """Differential-drive platform geometry (Table 1, Fig. 2) [m]."""

    a: float
    r_w: float
    x_l: float
    y_l: float
    x_r: float
    y_r: float
    z_m: float


@dataclass(frozen=True)
class Arm:
    """One arm: its URDF and the frame whose origin is the end-effector point."""

    urdf: Path
    frame: str


@dataclass(frozen=True)
class Gains:
    """Every gain of Eqs. 14-27 for one task, named as in the paper."""

    zeta: float
    sigma: float
    alpha: float
    rho: float
    lambda1: float
    lambda2: float
    lambda3: float
    b: float


@dataclass(frozen=True)
class Initial:
    """The robot's state at t = 0."""

    theta_l: tuple[float, ...]
    theta_r: tuple[float, ...]
    mu: float
    x_sl: float
    y_sl: float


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


@dataclass(frozen=True)
class Task:
    """One of the paper's tasks with everything resolved."""

    name: str
    description: str
    solver: str
    duration: float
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
    rate_hz: float
    theta_min: tuple[float, ...] = ()   # joint position limits from the URDFs, left then right [rad]
    theta_max: tuple[float, ...] = ()
    kkt_floor: float = 1e-3             # KK' eigenvalue below which K counts as near singular [m^2]
    stale_periods: int = 10             # periods without a fresh measurement before the robot stops
    tasks: dict[str, Task] = field(default_factory=dict)

    @property
    def n_omega(self) -> int:
        """Number of controlled velocities, 2 + 2m (wheels then joints)."""
        return 2 + 2 * self.m

    @property
    def period(self) -> float:
        """Control period h [s]."""
        return 1.0 / self.rate_hz

    def task(self, name: str) -> Task:
        """The task called `name`; an unknown name lists the valid ones."""
        if name not in self.tasks:
            raise ConfigError(f"unknown task {name!r}", value=name, allowed=sorted(self.tasks))
        return self.tasks[name]

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready view (paths as strings), for the resolved-config file."""

        def plain(obj: Any) -> Any:
            if isinstance(obj, Path):
                return str(obj)
            if isinstance(obj, dict):
                return {k: plain(v) for k, v in obj.items()}
            if isinstance(obj, (list, tuple)):
                return [plain(v) for v in obj]
            return obj

        return plain(asdict(self))


# --------------------------------------------------------------------------------------------
# Loading

_MISSING = object()


class _Reader:
    """Collects every problem of a config in one pass, then raises them together."""

    def __init__(self, source: str):
        self.source = source
        self.problems: list[str] = []

    def fail(self, where: str, message: str) -> None:
        self.problems.append(f"{where}: {message}")

    def table(self, data: dict, key: str, where: str, allowed: set[str], required: bool = True) -> dict:
        value = data.get(key, _MISSING)
        path = f"{where}.{key}" if where else key
        if value is _MISSING:
            if required:
                self.fail(path, "missing table")
            return {}
        if not isinstance(value, dict):
            self.fail(path, f"must be a table, got {value!r}")
            return {}
        self.unknown(value, path, allowed)
        return value

    def unknown(self, data: dict, where: str, allowed: set[str]) -> None:
        for key in data:
            if key not in allowed:
                self.fail(f"{where}.{key}" if where else key,
                          f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def number(self, data: dict, key: str, where: str, *, default: Any = _MISSING,
               positive: bool = False, nonneg: bool = False, nonzero: bool = False) -> float:
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is _MISSING:
            self.fail(path, "missing value")
            return math.nan
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(path, f"must be a finite number, got {value!r}")
            return math.nan
        if positive and value <= 0:
            self.fail(path, f"must be > 0, got {value!r}")
        if nonneg and value < 0:
            self.fail(path, f"must be >= 0, got {value!r}")
        if nonzero and value == 0:
            self.fail(path, f"must be non-zero (its sign is used), got {value!r}")
        return float(value)

    def vector(self, data: dict, key: str, where: str, *, default: Any = _MISSING) -> tuple[float, ...]:
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is _MISSING:
            self.fail(path, "missing value")
            return ()
        if not isinstance(value, (list, tuple)) or not value or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
            self.fail(path, f"must be a non-empty list of finite numbers, got {value!r}")
            return ()
        return tuple(float(v) for v in value)

    def string(self, data: dict, key: str, where: str, *, default: Any = _MISSING,
               choices: tuple[str, ...] | None = None) -> str:
        path = f"{where}.{key}"
        value = data.get(key, default)
        if value is _MISSING:
            self.fail(path, "missing value")
            return ""
        if not isinstance(value, str) or not value:
            self.fail(path, f"must be a non-empty string, got {value!r}")
            return ""
        if choices is not None and value not in choices:
            self.fail(path, f"got {value!r} (allowed: {', '.join(choices)})")
        return value

    def finish(self) -> None:
        if self.problems:
            lines = "\n  ".join(self.problems)
            raise ConfigError(f"invalid config {self.source}:\n  {lines}", value=self.problems)


def resolve_path(text: str, relative_to: Path) -> Path:
    """A config path: "pcvcc:NAME" is shipped with the package, anything else is relative to the
    file that names it."""
    if text.startswith(PACKAGE_PREFIX):
        name = text[len(PACKAGE_PREFIX):]
        for folder in (CONFIG_DIR, URDF_DIR):
            if (folder / name).exists():
                return folder / name
        return (URDF_DIR if name.endswith(".urdf") else CONFIG_DIR) / name
    path = Path(text)
    return path if path.is_absolute() else (relative_to / path).resolve()


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _read_toml(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict[str, Path]]:
    """The merged TOML tree of `path` and its `extends` chain, and for each arm the folder its
    URDF path is relative to."""
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}", value=str(path))
    if path in seen:
        raise ConfigError(f"config extends itself: {' -> '.join(map(str, seen + (path,)))}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path} is not valid TOML: {exc}", value=str(path)) from exc
    arm_dirs = {side: path.parent for side in data.get("arms", {}) if isinstance(data.get("arms"), dict)}
    parent = data.pop("extends", None)
    if parent is None:
        return data, arm_dirs
    if not isinstance(parent, str):
        raise ConfigError(f"{path}: extends must be a path string, got {parent!r}", value=parent)
    base, base_dirs = _read_toml(resolve_path(parent, path.parent), seen + (path,))
    return _merge(base, data), {**base_dirs, **arm_dirs}


def load_config(source: str | Path = DEFAULT_CONFIG) -> Config:
    """Load, resolve and validate a config.

    Args:
        source: a TOML path, or "pcvcc:NAME.toml" for a shipped one (default: the paper's
            simulation set).

    Raises:
        ConfigError: naming every invalid field, its value and what is allowed.
        ModelError: if an arm's URDF or frame cannot be used.
    """
    text = str(source)
    path = resolve_path(text, Path.cwd())
    data, arm_dirs = _read_toml(path)
    rd = _Reader(text)
    rd.unknown(data, "", {"name", "platform", "arms", "bounds", "controller", "faults", "gains", "initial",
                          "tasks"})

    name = rd.string(data, "name", "")
    if name and not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
        rd.fail("name", f"must be a C identifier fragment (letters, digits, _), got {name!r}")

    pt = rd.table(data, "platform", "", {"a", "r_w", "x_l", "y_l", "x_r", "y_r", "z_m"})
    platform = Platform(
        a=rd.number(pt, "a", "platform", positive=True),
        r_w=rd.number(pt, "r_w", "platform", positive=True),
        x_l=rd.number(pt, "x_l", "platform"),
        y_l=rd.number(pt, "y_l", "platform"),
        x_r=rd.number(pt, "x_r", "platform"),
        y_r=rd.number(pt, "y_r", "platform"),
        z_m=rd.number(pt, "z_m", "platform"),
    )

    arms_t = rd.table(data, "arms", "", {"left", "right"})
    arms: dict[str, Arm] = {}
    for side in ("left", "right"):
        at = rd.table(arms_t, side, "arms", {"urdf", "frame"})
        urdf = rd.string(at, "urdf", f"arms.{side}")
        frame = rd.string(at, "frame", f"arms.{side}")
        arms[side] = Arm(urdf=resolve_path(urdf, arm_dirs.get(side, path.parent)) if urdf else Path(),
                         frame=frame)

    ct = rd.table(data, "controller", "", {"rate_hz"}, required=False)
    rate_hz = rd.number(ct, "rate_hz", "controller", default=1000.0, positive=True)
    ft = rd.table(data, "faults", "", {"kkt_floor", "stale_periods"}, required=False)
    kkt_floor = rd.number(ft, "kkt_floor", "faults", default=1e-3, positive=True)
    stale_periods = rd.number(ft, "stale_periods", "faults", default=10, positive=True)
    if stale_periods == stale_periods and stale_periods != int(stale_periods):
        rd.fail("faults.stale_periods", f"must be a whole number of periods, got {stale_periods!r}")

    gains_t = rd.table(data, "gains", "", {"zeta", "sigma", "alpha", "rho"}, required=False)
    init_t = rd.table(data, "initial", "", {"theta_l", "theta_r", "mu", "x_sl", "y_sl"})
    bt = rd.table(data, "bounds", "", {"omega_max", "omega_min"})
    rd.finish()  # the structure must be sound before the arms are inspected

    from .model.arm_kinematics import inspect_arm  # imported late: it loads pinocchio

    infos = {side: inspect_arm(arm.urdf, arm.frame) for side, arm in arms.items()}
    m = infos["left"].nq
    if infos["right"].nq != m:
        rd.fail("arms.right", f"has {infos['right'].nq} joints but the left arm has {m}; "
                              "the two arms must have the same number of joints")
    n_omega = 2 + 2 * m

    def bound_vector(key: str, default: Any) -> tuple[float, ...]:
        value = bt.get(key, default)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = [value] * n_omega
        vec = rd.vector({key: value}, key, "bounds")
        if vec and len(vec) != n_omega:
            rd.fail(f"bounds.{key}", f"has {len(vec)} entries, needs 1 or 2 + 2m = {n_omega}")
        return vec

    omega_max = bound_vector("omega_max", _MISSING)
    omega_min = bound_vector("omega_min", [-v for v in omega_max] if omega_max else _MISSING)
    if omega_max and omega_min and len(omega_max) == len(omega_min):
        for i, (lo, hi) in enumerate(zip(omega_min, omega_max)):
            if not lo < 0 < hi:
                rd.fail("bounds", f"entry {i}: needs omega_min < 0 < omega_max, got [{lo}, {hi}]")

    def joints(table: dict, key: str, where: str, default: Any = _MISSING) -> tuple[float, ...]:
        vec = rd.vector(table, key, where, default=default)
        if vec and len(vec) != m:
            rd.fail(f"{where}.{key}", f"has {len(vec)} entries, the arms have m = {m} joints")
        return vec

    base_initial = dict(
        theta_l=joints(init_t, "theta_l", "initial"), theta_r=joints(init_t, "theta_r", "initial"),
        mu=rd.number(init_t, "mu", "initial"), x_sl=rd.number(init_t, "x_sl", "initial"),
        y_sl=rd.number(init_t, "y_sl", "initial"))
    base_gains = dict(zeta=rd.number(gains_t, "zeta", "gains", default=1e5, positive=True),
                      sigma=rd.number(gains_t, "sigma", "gains", default=1000.0, positive=True),
                      alpha=rd.number(gains_t, "alpha", "gains", default=10.0, nonneg=True),
                      rho=rd.number(gains_t, "rho", "gains", default=8.0))

    tasks_t = data.get("tasks", {})
    if not isinstance(tasks_t, dict) or not tasks_t:
        rd.fail("tasks", "needs at least one [tasks.NAME] table")
        tasks_t = {}
    tasks: dict[str, Task] = {}
    for tname, tt in tasks_t.items():
        where = f"tasks.{tname}"
        if not isinstance(tt, dict):
            rd.fail(where, "must be a table")
            continue
        rd.unknown(tt, where, {"description", "solver", "duration", "path", "gains", "target", "initial"})
        pth = rd.table(tt, "path", where, {"kind", "width", "height", "tilt_deg", "bulge", "yaw_deg", "period"})
        kind = rd.string(pth, "kind", f"{where}.path", choices=PATH_KINDS)
        defaults = PathSpec(kind="none")
        path_spec = PathSpec(
            kind=kind,
            width=rd.number(pth, "width", f"{where}.path", default=defaults.width, positive=True),
            height=rd.number(pth, "height", f"{where}.path", default=defaults.height, positive=True),
            tilt_deg=rd.number(pth, "tilt_deg", f"{where}.path", default=defaults.tilt_deg),
            bulge=rd.number(pth, "bulge", f"{where}.path", default=defaults.bulge, nonneg=True),
            yaw_deg=rd.number(pth, "yaw_deg", f"{where}.path", default=defaults.yaw_deg),
            period=rd.number(pth, "period", f"{where}.path", default=defaults.period, nonneg=True))
        gt = rd.table(tt, "gains", where,
                      {"zeta", "sigma", "alpha", "rho", "lambda1", "lambda2", "lambda3", "b"})
        gw = f"{where}.gains"
        gains = Gains(
            zeta=rd.number(gt, "zeta", gw, default=base_gains["zeta"], positive=True),
            sigma=rd.number(gt, "sigma", gw, default=base_gains["sigma"], positive=True),
            alpha=rd.number(gt, "alpha", gw, default=base_gains["alpha"], nonneg=True),
            rho=rd.number(gt, "rho", gw, default=base_gains["rho"]),
            lambda1=rd.number(gt, "lambda1", gw, nonneg=True),
            lambda2=rd.number(gt, "lambda2", gw, nonneg=True),
            lambda3=rd.number(gt, "lambda3", gw, nonneg=True),
            b=rd.number(gt, "b", gw, nonzero=True))
        it = rd.table(tt, "initial", where, {"theta_l", "theta_r", "mu", "x_sl", "y_sl"}, required=False)
        iw = f"{where}.initial"
        initial = Initial(
            theta_l=joints(it, "theta_l", iw, base_initial["theta_l"]),
            theta_r=joints(it, "theta_r", iw, base_initial["theta_r"]),
            mu=rd.number(it, "mu", iw, default=base_initial["mu"]),
            x_sl=rd.number(it, "x_sl", iw, default=base_initial["x_sl"]),
            y_sl=rd.number(it, "y_sl", iw, default=base_initial["y_sl"]))
        tg = rd.table(tt, "target", where, {"x_p", "y_p", "theta_lp", "theta_rp"})
        tw = f"{where}.target"

        def target_joints(key: str, start: tuple[float, ...]) -> tuple[float, ...]:
            if tg.get(key) == "initial":
                return start
            return joints(tg, key, tw)

        target = Target(x_p=rd.number(tg, "x_p", tw), y_p=rd.number(tg, "y_p", tw),
                        theta_lp=target_joints("theta_lp", initial.theta_l),
                        theta_rp=target_joints("theta_rp", initial.theta_r))
        tasks[tname] = Task(
            name=tname, description=rd.string(tt, "description", where, default=tname),
            solver=rd.string(tt, "solver", where, choices=SOLVERS),
            duration=rd.number(tt, "duration", where, positive=True),
            path=path_spec, gains=gains, target=target, initial=initial)
        if path_spec.kind == "none" and tasks[tname].solver == "tracking":
            rd.fail(where, "solver 'tracking' needs a path (path.kind 'ok' or 'hexagon')")
    rd.finish()
    return Config(name=name, source=text, platform=platform, left=arms["left"], right=arms["right"],
                  m=m, omega_min=omega_min, omega_max=omega_max, rate_hz=rate_hz,
                  theta_min=tuple(float(v) for side in ("left", "right") for v in infos[side].lower),
                  theta_max=tuple(float(v) for side in ("left", "right") for v in infos[side].upper),
                  kkt_floor=kkt_floor, stale_periods=int(stale_periods), tasks=tasks)
