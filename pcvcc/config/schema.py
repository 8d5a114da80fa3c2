"""The one typed configuration: what a config file says, every default resolved.

Each field is declared once, here: its default, and in its metadata (`spec`) its unit, its check
and what it is; the loader (pcvcc.config.load) reads a table's keys, defaults and checks from
these classes (pcvcc.config.fields.read_fields). Platform and Arm are the model layer's own types
(pcvcc.model); Platform's metadata is written as plain dicts, since that layer knows no config.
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

__all__ = ["Arm", "BASE_POSE_SOURCES", "CSV_COLUMNS", "Campaign", "Config", "ControllerSettings", "Dropout", "Grid",
           "ENCODER_BITS_MAX", "Gains", "IDEAL", "INTEGRATORS", "INTERPOLATIONS", "Initial", "KINEMATIC", "MUJOCO",
           "Monitors", "MujocoSpec", "PATH_KINDS", "PLANT_KINDS", "PRECISIONS", "PathSpec", "PlantSpec", "Platform",
           "SHAPES", "SOLVERS", "Target", "Task", "default_of", "spec"]

SOLVERS = ("tracking", "adjust")      # Eq. 27 and Eq. 37
PATH_KINDS = ("ok", "hexagon", "none", "waypoints", "csv")
# How a path of the user's own (waypoints, a recorded file) runs between its points: minimum-jerk
# segments that rest at each waypoint, or a C2 cubic spline through them that does not stop.
INTERPOLATIONS = ("min-jerk", "spline")
SHAPES = ("ok", "hexagon", "none")   # the paper's shapes, which share their parameters (as they always have)
CSV_COLUMNS = ("t", "l_x", "l_y", "l_z", "r_x", "r_y", "r_z")   # a recorded path's file
# The C's floating-point type: "double" (host, Cortex-M7's fpv5-d16) or "float" (single-precision
# FPUs such as the Cortex-M4F's fpv4-sp-d16). A float model is its own model ("<name>_f32").
PRECISIONS = ("double", "float")
BASE_POSE_SOURCES = ("true", "odometry")   # the pose from a localiser, or from the wheels' odometry


def default_of(cls: type, name: str) -> Any:
    """The default of field `name` of dataclass `cls` (the one place it is written)."""
    f = cls.__dataclass_fields__[name]
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise KeyError(f"{cls.__name__}.{name} has no default")


def spec(unit: str = "", check: str | None = None, doc: str = "", **rules: Any) -> dict[str, Any]:
    """A config field's metadata, `field(default=..., metadata=spec(...))`: its unit, its check and
    what it is, beside its declaration; pcvcc.config.fields.read_fields reads the field by them
    (its docstring lists the checks and rules)."""
    return dict(unit=unit, check=check, doc=doc, **rules)


@dataclass(frozen=True)
class Gains:
    """Every gain of Eqs. 14-27 for one task, named as in the paper. The four with defaults are
    shared by all tasks (the config's [gains] table); the criterion's are per task."""

    lambda1: float = field(metadata=spec("1/s", "nonneg", "mount-point convergence gain (Eq. 14)"))
    lambda2: float = field(metadata=spec("1/s", "nonneg", "wheel-mode convergence gain (Eq. 15)"))
    lambda3: float = field(metadata=spec("1/s", "nonneg", "joint convergence gain (Eqs. 16, 17)"))
    b: float = field(metadata=spec("-", "nonzero", "wheel mode: b < 0 keeps the heading, b > 0 turns on the spot"))
    zeta: float = field(default=1e5, metadata=spec(
        "1/s", "positive", "position-error feedback gain of the DNN (Eq. 27)"))
    sigma: float = field(default=1000.0, metadata=spec(
        "1/s", "positive", "convergence coefficient of the auxiliary state s (Eq. 26)"))
    alpha: float = field(default=10.0, metadata=spec("-", "nonneg", "criterion weight (Eq. 21)"))
    rho: float = field(default=8.0, metadata=spec("s", doc="time shift of g(t) = exp(t - rho) (Eq. 14)"))


@dataclass(frozen=True)
class Initial:
    """The robot's state at t = 0."""

    theta_l: tuple[float, ...]   # [rad]
    theta_r: tuple[float, ...]   # [rad]
    mu: float = field(metadata=spec("rad", doc="heading"))
    x_sl: float = field(metadata=spec("m", doc="left mount point in the world"))
    y_sl: float = field(metadata=spec("m", doc="see x_sl"))
    # A start given as a hand target [m], in the arm's base frame: load_config keeps it as written,
    # theta_X () until the task is set up (pcvcc.config.starts.solved_task solves it, preferring
    # the posture seed_X [rad] when given); () when the start is given as angles
    hand_l: tuple[float, ...] = ()
    hand_r: tuple[float, ...] = ()
    seed_l: tuple[float, ...] | None = None
    seed_r: tuple[float, ...] | None = None

    @property
    def solved(self) -> bool:
        """Whether both arms' start angles are known (given, or solved from the hand targets)."""
        return bool(self.theta_l) and bool(self.theta_r)


@dataclass(frozen=True)
class Target:
    """The criterion's targets: s_l's plane position and the joint angles (Eqs. 13, 16, 17)."""

    x_p: float = field(metadata=spec("m", doc="s_l's target in the plane (Eq. 13)"))
    y_p: float = field(metadata=spec("m", doc="see x_p"))
    theta_lp: tuple[float, ...]
    theta_rp: tuple[float, ...]
    # a joint target given from the start ("initial", { offset = ... }) whose start is a hand
    # target not yet solved: theta_Xp is the start plus this once solved (None: theta_Xp is known)
    offset_lp: tuple[float, ...] | None = None
    offset_rp: tuple[float, ...] | None = None


@dataclass(frozen=True)
class PathSpec:
    """The desired end-effector path of a task: its kind and its shape parameters [m]."""

    kind: str = field(metadata=spec(doc="PATH_KINDS", choices=PATH_KINDS))
    width: float = field(default=0.3, metadata=spec("m", "positive", "\"OK\": letter box across", paths=SHAPES))
    height: float = field(default=0.2, metadata=spec("m", "positive", "\"OK\": letter box up the board", paths=SHAPES))
    tilt_deg: float = field(default=45.0, metadata=spec(
        "deg", doc="\"OK\": board tilt from the horizontal", paths=SHAPES))
    bulge: float = field(default=0.025, metadata=spec(
        "-", "nonneg", "hexagon: how far the vertices stand out of the circle", paths=SHAPES))
    yaw_deg: float = field(default=0.0, metadata=spec(
        "deg", doc="hexagon: plane turned about the vertical; 0 faces forward", paths=SHAPES))
    period: float = field(default=0.0, metadata=spec(
        "s", "nonneg", "> 0: the path repeats with this period (soak runs)", paths=SHAPES))
    scale: float = field(default=1.0, metadata=spec(
        "-", "positive", "each hand's path, as an offset from its start, times this"))
    interp: str = field(default="min-jerk", metadata=spec(
        doc="waypoints and csv: how the path runs between its points (a csv path is always a spline)",
        choices=INTERPOLATIONS, paths=("waypoints",)))
    l: tuple[tuple[float, ...], ...] = field(default=(), metadata=spec(
        "s, m", doc="waypoints and csv: the left hand's rows (t, x, y, z), offsets from its start in the world "
                    "frame", paths=("waypoints",)))
    r: tuple[tuple[float, ...], ...] = field(default=(), metadata=spec(
        "s, m", doc="the right hand's", paths=("waypoints",)))
    file: str = field(default="", metadata=spec(
        doc="csv: the recorded file as the config names it (its rows are l and r)", paths=("csv",)))


@dataclass(frozen=True)
class Task:
    """One task with everything resolved, except a start given as hand targets: that is solved
    when the task is set up (Initial; pcvcc.config.starts.solved_task)."""

    name: str
    description: str
    solver: str = field(metadata=spec(doc="Eq. 27 or Eq. 37", choices=SOLVERS))
    duration: float = field(metadata=spec("s", "positive", "how long the task runs"))
    path: PathSpec
    gains: Gains
    target: Target
    initial: Initial


@dataclass(frozen=True)
class ControllerSettings:
    """What the law is told about the robot it drives, in datasheet units: how old a reading is
    when it arrives, how its servos lag and sag, how its encoders and localiser err. The
    estimator's gains are designed from them (pcvcc.controller.kalman); the gain_* keys only
    override that design.

    The defaults are the paper's law: a fresh, exact reading every period and servos that follow
    their command at once.
    """

    delay_periods: int = field(default=0, metadata=spec(
        "periods", "nonneg", "a measurement's age on arrival, when not given with it"))
    lag_s: tuple[float, ...] = field(default=(), metadata=spec(
        "s", doc="each servo's first-order time constant (2 + 2m; () = none)", kind="per_servo"))
    encoder_rad: float = field(default=0.0, metadata=spec(
        "rad", "nonneg", "wheel and joint encoder resolution (0 = exact)"))
    joint_noise_rad: float = field(default=0.0, metadata=spec("rad", "nonneg", "Gaussian noise on each joint reading"))
    pose_noise: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata=spec(
        "m, m, rad", doc="the localiser's noise on x_sp, y_sp and mu", kind="pose_noise"))
    base_pose: str = field(default="true", metadata=spec(
        doc="the pose from a localiser (\"true\") or the wheels' odometry", choices=BASE_POSE_SOURCES))
    slip: float = field(default=0.0, metadata=spec(
        "-", "nonneg", "the platform may fall short of its wheel rates by this share",
        below=(1, "a share of the wheel rates")))
    servo_droop: tuple[float, ...] = field(default=(), metadata=spec(
        "rad/s", doc="each servo's largest speed shortfall under load (() = none)", kind="per_servo"))
    accel_limit: tuple[float, ...] = field(default=(), metadata=spec(
        "rad/s^2", doc="each servo's largest |d omega / dt|: the commands are shaped within it and the pre-run "
                       "refuses a path that needs more (() or 0 = none)", kind="per_servo"))
    speed_accuracy: float = field(default=1e-4, metadata=spec(
        "-", "positive", "a servo's speed error, a share of its velocity bound"))
    latency_margin_periods: int = field(default=1, metadata=spec(
        "periods", "nonneg", "the reading may be this many periods later than told ..."))
    lag_margin: float = field(default=2.0, metadata=spec(
        "-", "positive", "... and the servos this many times slower (the robustness rule's guard)",
        at_least=(1, "a factor the servos may be slower than told")))
    gain_pose: float | None = field(default=None, metadata=spec(
        "-", doc="estimator gain override of x_sp, y_sp, mu (None: designed)", kind="gain"))
    gain_wheels: float | None = field(default=None, metadata=spec("-", doc="... of the wheel angles", kind="gain"))
    gain_joints: float | None = field(default=None, metadata=spec("-", doc="... of the joint angles", kind="gain"))


@dataclass(frozen=True)
class Monitors:
    """The step's monitors (each stops the robot and latches its fault bit)."""

    track_lost_m: float = field(default=0.01, metadata=spec(
        "m", "positive", "tracking counts as lost above this |r_p - r| ..."))
    track_lost_s: float = field(default=0.2, metadata=spec("s", "positive", "... held this long"))
    oscillation_step: float = field(default=0.3, metadata=spec(
        "rad/s", "positive", "a change of a command this large counts ..."))
    oscillation_window_s: float = field(default=0.05, metadata=spec(
        "s", "positive", "... and oscillation_reversals reversals of such changes within this window flag "
                         "an oscillation"))
    oscillation_reversals: float = field(default=2.0, metadata=spec(
        "-", "positive", "reversals within oscillation_window_s that flag an oscillation"))
    innovation_sigmas: float = field(default=6.0, metadata=spec(
        "-", "positive", "a reading this many spreads off the estimate, smoothed over ..."))
    innovation_window_s: float = field(default=0.05, metadata=spec("s", "positive", "... this window, stops the robot"))
    step_lag_factor: float = field(default=2.0, metadata=spec(
        "-", "positive", "on a commanded change the innovation monitor allows servos this many times slower than "
                         "told (a saturating step)", at_least=(1, "a factor the servos may be slower than told")))
    mismatch_sigmas: float = field(default=6.0, metadata=spec(
        "-", "positive", "an estimate biased by a servo lag the law was not told, this many innovation spreads "
                         "beyond the latency guarded, smoothed over ..."))
    mismatch_window_s: float = field(default=0.1, metadata=spec("s", "positive", "... this window, stops the robot"))
    recovery_step: float = field(default=0.1, metadata=spec(
        "rad/s", "positive", "after a stop a command changes by at most this per period"))


KINEMATIC = "kinematic"   # the world pcvcc writes itself (pcvcc.tasks.world), in Python and in C
MUJOCO = "mujoco"         # the robot in MuJoCo (pcvcc.physics), Python side only
PLANT_KINDS = (KINEMATIC, MUJOCO)
INTEGRATORS = ("implicitfast", "implicit", "RK4", "Euler")   # MuJoCo's


@dataclass(frozen=True)
class MujocoSpec:
    """A MuJoCo plant's physics: every number its model is built from besides the platform's
    geometry and the arms' URDFs (docs/physics.md, "The robot in MuJoCo", gives each one's source).

    The platform frame is the kinematic model's: origin at the axle midpoint, X forward, Z up; the
    floor is at z = -r_w, so that a wheel standing on it has its axle at z = 0.
    """

    timestep: float = field(default=2e-4, metadata=spec(
        "s", "positive", "physics step; a whole number of them per control period"))
    integrator: str = field(default="implicitfast", metadata=spec(doc="MuJoCo's integrator", choices=INTEGRATORS))
    chassis_mass: float = field(default=100.0, metadata=spec(
        "kg", "positive", "the platform without its wheels (arm bases included)"))
    chassis_size: tuple[float, ...] = field(default=(1.3, 1.1, 0.3), metadata=spec(
        "m", "positive", "its box, full lengths along X, Y, Z", size=3))
    chassis_center: tuple[float, ...] = field(default=(0.0, 0.0, 0.25), metadata=spec(
        "m", doc="the box's centre = centre of mass", size=3))
    wheel_mass: float = field(default=5.0, metadata=spec(
        "kg", "positive", "each drive wheel (a solid disc of radius r_w)"))
    wheel_width: float = field(default=0.08, metadata=spec("m", "positive", "each drive wheel's width"))
    caster_radius: float = field(default=0.05, metadata=spec("m", "positive", "ball casters on the centre line"))
    caster_x: tuple[float, ...] = field(default=(0.6, -0.6), metadata=spec("m", doc="their positions along X"))
    floor_friction: float = field(default=1.0, metadata=spec(
        "-", "positive", "sliding friction of the wheels on the floor"))
    wheel_kv: float = field(default=400.0, metadata=spec(
        "N m s/rad", "positive", "wheel velocity servo gain: torque = kv (u - phi')"))
    wheel_effort: float = field(default=80.0, metadata=spec("N m", "positive", "its torque limit"))
    wheel_armature: float = field(default=0.05, metadata=spec(
        "kg m^2", "nonneg", "the motor's reflected rotor inertia"))
    joint_kv_per_effort: float = field(default=20.0, metadata=spec(
        "s/rad", "positive", "joint servo gain kv = this x the URDF effort limit"))
    joint_armature: float = field(default=0.1, metadata=spec(
        "kg m^2", "nonneg", "each joint's reflected rotor inertia"))
    contact_timeconst: float = field(default=0.002, metadata=spec(
        "s", "positive", "contact stiffness as MuJoCo's solref time constant"))
    settle_s: float = field(default=0.2, metadata=spec(
        "s", "nonneg", "the settle phase before t = 0: the servos hold the start pose while the platform comes "
                       "to rest on its contacts"))

    def substeps(self, period: float) -> int | None:
        """Physics steps per control period of `period` seconds; None when the timestep does not
        divide it into whole steps (to 1e-9 of a step)."""
        steps = period / self.timestep
        return int(round(steps)) if abs(steps - round(steps)) <= 1e-9 * max(1.0, steps) else None


@dataclass(frozen=True)
class Dropout:
    """Readings that go missing (a plant's `dropout = { every = N, periods = [a, b] }`): a dropout
    starts on average every N periods (from one start to the next uniform in b + 1 .. 2N - b - 1
    periods) and lasts a..b periods, during which the old reading is delivered again, its seq
    unchanged (pcvcc.tasks.world.Sensors)."""

    every: int = field(metadata=spec("periods", "positive", "mean periods from the start of one dropout to the next"))
    periods: tuple[int, int]               # each lasts from a to b periods [periods]


@dataclass(frozen=True)
class PlantSpec:
    """A plant the controller can be run against: the robot as the sensors and motors make it.

    Each field's metadata (spec) says its unit, check and meaning; a key that is `kinematic` is the
    kinematic world's alone, the reason a MuJoCo plant refuses it. Besides:
        controller: what the law is told in this scenario (the config's [controller] settings
            with the plant's own `controller` table on top).
        kind: "kinematic" moves the robot by the world's formula (lag_s, velocity_limit and slip
            are its servos and wheels); "mujoco" by MuJoCo's physics (`mujoco`), with the same
            sensors (delay, encoders, noise, odometry) on top and velocity_limit on the commands.
    """

    name: str
    description: str = field(default="", metadata=spec(doc="what the plant stands for (default: its name)"))
    delay_periods: int = field(default=0, metadata=spec(
        "periods", "nonneg", "the measurement is this many periods old"))
    lag_s: tuple[float, ...] = field(default=(), metadata=spec(
        "s", doc="first-order servo lag per channel, v' = (u - v)/tau (() = none)", kind="per_channel",
        kinematic="a MuJoCo plant's servos and wheels are its physics"))
    velocity_limit: tuple[float, ...] = field(default=(), metadata=spec(
        "rad/s", doc="servo velocity saturation per channel (() = none)", kind="per_channel"))
    encoder_rad: float = field(default=0.0, metadata=spec(
        "rad", "nonneg", "wheel and joint encoder resolution (0 = exact)"))
    joint_noise_rad: float = field(default=0.0, metadata=spec("rad", "nonneg", "Gaussian noise on each joint angle"))
    pose_noise: tuple[float, ...] = field(default=(0.0, 0.0, 0.0), metadata=spec(
        "m, m, rad", doc="Gaussian noise on x_sp, y_sp and mu", kind="pose_noise"))
    slip: float = field(default=0.0, metadata=spec(
        "-", "nonneg", "the platform moves with (1 - slip) of its wheel rates", below=(1, "a share of the wheel rates"),
        kinematic="a MuJoCo plant's servos and wheels are its physics"))
    base_pose: str = field(default="true", metadata=spec(
        doc="\"true\" (a localiser) or \"odometry\" (from the wheel encoders)", choices=BASE_POSE_SOURCES))
    seed: int = field(default=1, metadata=spec(check="nonneg", doc="of the noise generator"))
    age_periods: tuple[int, ...] = field(default=(), metadata=spec(
        "periods", doc="each reading's age drawn from a..b periods (() = delay_periods)", kind="ages"))
    age_known: bool = field(default=False, metadata=spec(
        doc="the step is given each reading's age (its input `age`; else -1)"))
    dropout: Dropout | None = field(default=None, metadata=spec(
        doc="readings missing for a while now and then (None: never)", kind="dropout"))
    period_jitter: float = field(default=0.0, metadata=spec(
        "-", "nonneg", "each control period's true duration is uniform in (1 +- this) h",
        below=(1, "a share of the period"), kinematic="a MuJoCo plant steps whole periods of its physics"))
    accel_limit: tuple[float, ...] = field(default=(), metadata=spec(
        "rad/s^2", doc="each servo's largest |d omega / dt| (() or 0 = none)", kind="per_servo",
        kinematic="a MuJoCo plant's servos and wheels are its physics"))
    expect: tuple[str, ...] = field(default=(), metadata=spec(
        doc="what its run must do in `pcvcc robustness` (() = follow the path within run.max_err, no fault): "
            "\"fault\" (any fault bit), fault bits by name (each raised), \"off-path\" (over run.max_err, no "
            "fault unless named)", kind="expect"))
    controller: ControllerSettings = ControllerSettings()
    kind: str = field(default=KINEMATIC, metadata=spec(doc="how the robot moves", choices=PLANT_KINDS))
    mujoco: MujocoSpec | None = None       # the physics of a "mujoco" plant

    @property
    def ages(self) -> tuple[int, int]:
        """The shortest and longest age of a reading [periods]: age_periods, or the fixed delay."""
        return (self.age_periods[0], self.age_periods[1]) if self.age_periods else (self.delay_periods,) * 2


IDEAL = "ideal"  # the plant every config has: today's exact kinematic plant


@dataclass(frozen=True)
class Config:
    """The whole, resolved configuration of one robot. A field whose metadata names a `table` is
    that table's key (metadata `key`, when it is not the field's name) in the config file."""

    name: str
    source: str
    platform: Platform
    left: Arm
    right: Arm
    m: int
    omega_min: tuple[float, ...]
    omega_max: tuple[float, ...]
    rate_hz: float = field(default=1000.0, metadata=spec("Hz", "positive", "the control rate", table="controller"))
    theta_min: tuple[float, ...] = ()   # joint position limits from the URDFs, left then right [rad]
    theta_max: tuple[float, ...] = ()
    kkt_floor: float = field(default=1e-3, metadata=spec(
        "m^2", "positive", "KK' eigenvalue below which K counts as near singular", table="faults"))
    stale_periods: int = field(default=10, metadata=spec(
        "periods", "positive", "periods without a fresh measurement before the robot stops", table="faults"))
    max_delay_periods: int = field(default=2, metadata=spec(
        "periods", "nonneg", "the longest delay the generated step can be told", table="controller"))
    controller: ControllerSettings = ControllerSettings()
    monitors: Monitors = Monitors()
    prerun_rate_hz: float = field(default=100.0, metadata=spec(
        "Hz", "positive", "rate of the kinematic pre-run that checks a path before a run", table="prerun",
        key="rate_hz"))
    prerun_max_err: float = field(default=1e-3, metadata=spec(
        "m", "positive", "a path the pre-run follows worse than this is refused", table="prerun", key="max_err"))
    run_max_err: float = field(default=1e-3, metadata=spec(
        "m", "positive", "a run whose max |r_p - r| exceeds this did not follow its path (default: prerun.max_err)",
        table="run", key="max_err"))
    log_full_s: float = field(default=60.0, metadata=spec(
        "s", "positive", "a run's log keeps every period for this long ...", table="run"))
    log_rate_hz: float = field(default=10.0, metadata=spec(
        "Hz", "positive", "... and this many rows a second after it (the metrics see every period)", table="run"))
    tasks: dict[str, Task] = field(default_factory=dict)
    plants: dict[str, PlantSpec] = field(default_factory=dict)
    precision: str = field(default="double", metadata=spec(
        doc="the generated C's real type", choices=PRECISIONS, table="codegen"))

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

    def plant(self, name: str) -> PlantSpec:
        """The plant called `name`; an unknown name lists the valid ones."""
        if name not in self.plants:
            raise ConfigError(f"unknown plant {name!r}", value=name, allowed=sorted(self.plants))
        return self.plants[name]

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

    def at_precision(self, precision: str | None) -> "Config":
        """This config generated in another precision. The C differs, so it is another model: a
        double config in float is named "<name>_f32" (a config that says float keeps its name)."""
        if precision is None or precision == self.precision:
            return self
        if precision not in PRECISIONS:
            raise ConfigError(f"unknown precision {precision!r}", value=precision, allowed=PRECISIONS)
        name = f"{self.name}_f32" if precision == "float" else self.name.removesuffix("_f32")
        return dataclasses.replace(self, name=name, precision=precision)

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


ENCODER_BITS_MAX = 52   # a double's mantissa: 2 pi / 2^bits is no finer past it


@dataclass(frozen=True)
class GridExpect:
    """What every row of a campaign grid must do besides raising no fault (`expect = { ... }` in
    [campaign.grids.NAME] or [campaign]; docs/robustness.md, "What a grid's row must do").

    With `twin`, a row whose `twin` axis is not 0 is judged against its twin, the row of the same
    specs with that axis at 0 (no lag, exact encoders, no noise, no delay, no acceleration limit):
    its max error must be within `within` times the twin's worst over the seeds. The twins
    themselves, and every row of a grid without `twin`, are held to run.max_err. With
    `max_chatter`, every row's chatter_rms must be within it too.
    """

    twin: str | None = field(default=None, metadata=spec(
        doc="the axis whose 0 row each row is compared with (lag_s, encoder_bits, ...; the grid must vary it, 0 "
            "included)"))
    within: float | None = field(default=None, metadata=spec(
        "1", doc="the most a row's max error may be, as a multiple of its twin's (>= 1; with twin)"))
    max_chatter: float | None = field(default=None, metadata=spec(
        "rad/s", doc="the most chatter_rms a row may have (> 0)"))


@dataclass(frozen=True)
class Grid:
    """One grid of the campaign: the product of its axes, each point one kinematic plant with
    those sensors and servos whose law is told the same specs. An axis that is None is not
    varied: the ideal plant's truth and the config's [controller] for what the law is told. An
    axis's metadata `axis` is (whole numbers, smallest, largest (None: no limit), what its
    entries are)."""

    encoder_bits: tuple[int, ...] | None = field(default=None, metadata=spec(
        "bits", doc="wheel and joint encoders: 2 pi / 2^bits [rad] (0 = exact); at most a double's mantissa, past "
                    "which 2 pi / 2^bits is no finer", axis=(True, 0, ENCODER_BITS_MAX,
                                                            "encoder resolutions in bits (0 = exact)")))
    pose_noise: tuple[float, ...] | None = field(default=None, metadata=spec(
        "m, m, rad", doc="the localiser's noise on x_sp, y_sp and mu, each",
        axis=(False, 0.0, None, "localiser noise levels [m and rad]")))
    delay_periods: tuple[int, ...] | None = field(default=None, metadata=spec(
        "periods", doc="a reading's age on arrival (at most controller.max_delay_periods: what the law is told must "
                       "fit the step's history)", axis=(True, 0, None, "delays [periods]")))
    lag_s: tuple[float, ...] | None = field(default=None, metadata=spec(
        "s", doc="every servo's first-order time constant", axis=(False, 0.0, None, "servo lags [s]")))
    accel_limit: tuple[float, ...] | None = field(default=None, metadata=spec(
        "rad/s^2", doc="every servo's largest |d omega / dt| (0 = none)",
        axis=(False, 0.0, None, "servo acceleration limits [rad/s^2] (0 = none)")))
    expect: GridExpect | None = field(default=None, metadata=spec(
        doc="what each row must do besides raising no fault (GridExpect; None: within run.max_err)"))

    @property
    def varied(self) -> bool:
        """Whether any axis is given."""
        return any(getattr(self, name) is not None for name in grid_axes())


def grid_axes() -> tuple[str, ...]:
    """The names of Grid's axes (its fields with an `axis` in their metadata), in order."""
    return tuple(f.name for f in dataclasses.fields(Grid) if "axis" in f.metadata)


@dataclass(frozen=True)
class Campaign(Grid):
    """A campaign of sensor and servo specifications x seeds (`pcvcc campaign`; the config's
    [campaign] table or the command line): the grid of its own axes (the table's top-level keys,
    each replaced by its command-line option), and its named grids ([campaign.grids.NAME], left
    out when the command line gives an axis, or chosen by --grid). A point in two grids runs once."""

    task: str = "ok-straight"
    grids: tuple[tuple[str, Grid], ...] = ()         # the named grids, in the file's order
    seeds: tuple[int, ...] = (1,)                    # of the noise generator (`seeds = N`: 1 .. N)
    steps: int | None = None                         # run only the first N periods (None: the whole task)
