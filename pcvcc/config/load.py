"""load_config: a TOML file (and its `extends` chain) to one resolved, checked Config.

Three jobs, in order, each collecting every problem it finds before anything runs:
1. structure: the tables and scalar fields (`_read_structure`; a flat table's fields by `read_fields`);
2. the arms: each URDF inspected for its chain's joints and limits, which fixes m
   (`_inspect_arms`); arms of different m stop here, since every later size would be wrong too;
3. what depends on m: the velocity bounds, capped by the URDFs' (`_read_bounds`), what the law is
   told (`_read_controller`), the plants (`_read_plants`), the start poses, given as angles
   (checked against the URDF limits) or as hand targets (kept as written: a task's start is
   solved when the task is set up, pcvcc.config.starts), and the tasks (`_read_initial`, `_read_tasks`).
A problem with a value inherited through `extends` names the file it came from.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pcvcc.config.fields import MISSING, FieldReader, defaulted, keys, read_fields
from pcvcc.config.schema import (CSV_COLUMNS, IDEAL, MUJOCO, PATH_KINDS, Arm, Campaign, Config, ControllerSettings,
                                 Dropout, Gains, Grid, GridExpect, Initial, Monitors, MujocoSpec, PathSpec, PlantSpec,
                                 Platform, Target, Task, default_of)
from pcvcc.config.source import DEFAULT_CONFIG, display_name, read_toml_with_origins, resolve_path
from pcvcc.errors import ConfigError, ModelError, reported_as
from pcvcc.model.urdf import FRAME_TYPES, ArmInfo, inspect_arm

# the file's own layout: its top-level tables are not one dataclass's fields ([arms] holds Config's
# left and right, [bounds] its omega_min and omega_max, [gains] and [initial] the tasks' defaults,
# [campaign] another command's)
_TOP_LEVEL = {"name", "platform", "arms", "bounds", "campaign", "codegen", "controller", "faults", "gains", "initial",
              "monitors", "plants", "prerun", "run", "tasks"}
# a plant's fields read apart: its name is its table's, its description defaults to that name,
# what the law is told lies over [controller], its physics are read for a MuJoCo plant only
_PLANT_OWN = ("name", "description", "controller", "mujoco")
# a start's keys: Initial's fields (the poses, the postures the hand targets' solutions prefer)
_INITIAL = keys(Initial)
# a task's joint targets: read apart, since "initial" and an offset follow its start
_JOINT_TARGETS = {"theta_lp", "theta_rp", "offset_lp", "offset_rp"}
_SIDES = (("left", "l"), ("right", "r"))
_C_FRAGMENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*")   # a name its C symbols can carry


@dataclass
class _Structure:
    """What the first pass read: scalars resolved, tables kept for the passes that need m."""

    name: str
    platform: Platform
    arms: dict[str, Arm]
    rate_hz: float
    kkt_floor: float
    stale_periods: int
    max_delay_periods: int
    monitors: Monitors
    controller: dict            # the [controller] table (what the law is told needs m)
    plants: dict                # the [plants] table
    gains: dict[str, float]     # the shared gains, defaults resolved
    initial: dict               # the [initial] table
    bounds: dict                # the [bounds] table
    tasks: dict                 # the [tasks] table


@reported_as(ConfigError, lambda source=DEFAULT_CONFIG: f"cannot load config {source}")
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
    data, arm_dirs, origins = read_toml_with_origins(path)
    rd = FieldReader(text, path, origins)
    st = _read_structure(rd, data, arm_dirs, path.parent)
    prerun, _ = _config_table(rd, data, "prerun")   # how `pcvcc run` checks a task's path before it starts
    # the accuracy a run must follow its path to (default: the pre-run's), how much of its log is kept
    prerun.update(_config_table(rd, data, "run", base={"run_max_err": prerun["prerun_max_err"]})[0])
    rd.finish()  # the structure must be sound before the arms are inspected
    infos = _inspect_arms(rd, st.arms)
    m = infos["left"].nq
    omega_min, omega_max = _read_bounds(rd, st.bounds, 2 + 2 * m, infos)
    controller = _read_controller(rd, st.controller, "controller", 2 + 2 * m, st.max_delay_periods)
    plants = _read_plants(rd, st.plants, 2 + 2 * m, controller, st.max_delay_periods, 1.0 / st.rate_hz)
    tasks = _read_tasks(rd, st, m, infos)
    precision = _config_table(rd, data, "codegen")[0]["precision"]   # the C's precision
    rd.finish()
    return Config(name=st.name, source=text, platform=st.platform, left=st.arms["left"], right=st.arms["right"],
                  m=m, omega_min=omega_min, omega_max=omega_max, rate_hz=st.rate_hz,
                  theta_min=tuple(float(v) for side in ("left", "right") for v in infos[side].lower),
                  theta_max=tuple(float(v) for side in ("left", "right") for v in infos[side].upper),
                  kkt_floor=st.kkt_floor, stale_periods=st.stale_periods, max_delay_periods=st.max_delay_periods,
                  controller=controller, monitors=st.monitors, tasks=tasks, plants=plants, precision=precision,
                  **prerun)


def _config_table(rd: FieldReader, data: dict, table: str, base: dict | None = None,
                  also: Iterable[str] = ()) -> tuple[dict[str, Any], dict]:
    """The fields of Config that a top-level [table] holds (their metadata's `table`), read, and
    the table itself (whose keys may also be `also`)."""
    skip = {f.name for f in dataclasses.fields(Config) if f.metadata.get("table") != table}
    tbl = rd.table(data, table, "", keys(Config, skip=skip) | set(also), required=False)
    return read_fields(rd, tbl, table, Config, base=base, skip=skip), tbl


def _read_name(rd: FieldReader, data: dict) -> str:
    """The config's name, which its C symbols, build/<name> and results/<name> carry: the file's
    own `name`, else its file name's stem ('-', '.' and spaces as '_'), never the name of a file
    it extends (whose build and results it would overwrite)."""
    own = rd.origin("name") in (None, rd.path)   # set by this file (or a config made in code)
    if own and "name" in data:
        name = rd.string(data, "name", "")
        if not _C_FRAGMENT.fullmatch(name):
            rd.fail("name", f"must be a C identifier fragment (letters, digits, _), got {name!r}")
        return name
    stem = re.sub(r"[-. ]", "_", rd.path.stem)
    if not _C_FRAGMENT.fullmatch(stem):
        # this file's own key, though the file it extends sets one: no "(from ...)" label
        rd.problems.append(f"name: missing, and the file name {rd.path.name!r} makes no C identifier fragment "
                           "(letters, digits, _): give name = \"...\"")
    return stem


def _read_structure(rd: FieldReader, data: dict, arm_dirs: dict[str, Path], config_dir: Path) -> _Structure:
    rd.unknown(data, "", _TOP_LEVEL)
    name = _read_name(rd, data)

    platform = Platform(**read_fields(rd, rd.table(data, "platform", "", keys(Platform)), "platform", Platform))

    arms_t = rd.table(data, "arms", "", {"left", "right"})
    arms = {side: _read_arm(rd, rd.table(arms_t, side, "arms", keys(Arm)), f"arms.{side}",
                            arm_dirs.get(side, config_dir)) for side in ("left", "right")}

    told, ct = _config_table(rd, data, "controller", also=keys(ControllerSettings))
    faults, _ = _config_table(rd, data, "faults")
    gt = rd.table(data, "gains", "", defaulted(Gains), required=False)
    return _Structure(
        name=name, platform=platform, arms=arms, **told, **faults,
        monitors=Monitors(**read_fields(rd, rd.table(data, "monitors", "", keys(Monitors), required=False), "monitors",
                                        Monitors)),
        controller={k: v for k, v in ct.items() if k in keys(ControllerSettings)},
        plants=data.get("plants", {}),
        gains=read_fields(rd, gt, "gains", Gains, skip=keys(Gains) - defaulted(Gains)),
        initial=rd.table(data, "initial", "", _INITIAL),
        bounds=rd.table(data, "bounds", "", {"omega_max", "omega_min"}),
        tasks=data.get("tasks", {}))


def _read_arm(rd: FieldReader, at: dict, where: str, folder: Path) -> Arm:
    """One [arms.SIDE] table: the URDF and frame, and optionally the base link, the locked
    joints' values and the mount orientation."""
    urdf = rd.string(at, "urdf", where)
    frame = rd.string(at, "frame", where)
    base = rd.string(at, "base", where) if "base" in at else default_of(Arm, "base")
    frame_type = rd.string(at, "frame_type", where, choices=tuple(k for k in FRAME_TYPES if k)) \
        if "frame_type" in at else default_of(Arm, "frame_type")
    lock_t = at.get("lock", {})
    lock: list[tuple[str, float]] = []
    if isinstance(lock_t, dict):
        lock = [(str(k), rd.number(lock_t, k, f"{where}.lock")) for k in lock_t]
    else:
        rd.fail(f"{where}.lock", f"must be a table of joint = value [rad or m], got {lock_t!r}")
    rpy = rd.vector(at, "mount_rpy", where, default=default_of(Arm, "mount_rpy"))
    if rpy and len(rpy) != 3:
        rd.fail(f"{where}.mount_rpy", f"has {len(rpy)} entries, needs 3 (roll, pitch, yaw [rad])")
    return Arm(urdf=resolve_path(urdf, folder) if urdf else Path(), frame=frame, base=base, frame_type=frame_type,
               lock=tuple(sorted(lock)), mount_rpy=tuple(rpy) if len(rpy) == 3 else default_of(Arm, "mount_rpy"))


def _inspect_arms(rd: FieldReader, arms: dict[str, Arm]) -> dict[str, ArmInfo]:
    """Each arm's URDF read and checked; both arms must have the same number of joints.

    Raises:
        ModelError: an arm cannot be used; the message starts with its config table.
    """
    infos = {}
    for side, arm in arms.items():
        try:
            infos[side] = inspect_arm(arm)
        except ModelError as exc:
            raise ModelError(f"{rd.label(f'arms.{side}')}: {exc}", value=exc.value) from exc
    m = infos["left"].nq
    if infos["right"].nq != m:
        rd.fail("arms.right", f"has {infos['right'].nq} joints ({', '.join(infos['right'].joint_names)}) but the "
                              f"left arm has {m} ({', '.join(infos['left'].joint_names)}); the two arms must have "
                              "the same number of joints")
        rd.finish()  # every size read after this follows m: stop rather than report each one again
    return infos


def _per_channel(rd: FieldReader, table: dict, key: str, where: str, n_omega: int, default: Any = MISSING,
                 *, nonneg: bool = False) -> tuple[float, ...]:
    """A value per controlled velocity (wheels then joints): a scalar for all, or 2 + 2m entries."""
    value = table.get(key, default)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value] * n_omega
    vec = rd.vector({key: value}, key, where)
    if vec and len(vec) != n_omega:
        rd.fail(f"{where}.{key}", f"has {len(vec)} entries, needs 1 or 2 + 2m = {n_omega}")
    if nonneg and any(v < 0 for v in vec):
        rd.fail(f"{where}.{key}", f"must be >= 0, got {list(vec)}")
    return vec


def _read_bounds(rd: FieldReader, bt: dict, n_omega: int,
                 infos: dict[str, ArmInfo]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """omega_min and omega_max, each a scalar (for all entries) or 2 + 2m entries; omega_min
    defaults to -omega_max. A joint's bounds are the config's or its URDF velocity limit,
    whichever is tighter."""
    omega_max = _per_channel(rd, bt, "omega_max", "bounds", n_omega)
    omega_min = _per_channel(rd, bt, "omega_min", "bounds", n_omega,
                             [-v for v in omega_max] if omega_max else MISSING)
    if omega_max and omega_min and len(omega_max) == len(omega_min):
        for i, (lo, hi) in enumerate(zip(omega_min, omega_max)):
            if not lo < 0 < hi:
                rd.fail("bounds", f"entry {i}: needs omega_min < 0 < omega_max, got [{lo}, {hi}]")
    if len(omega_max) == n_omega and len(omega_min) == n_omega:
        cap = [math.inf, math.inf] + [float(v) for side in ("left", "right") for v in infos[side].velocity]
        omega_max = tuple(min(v, c) for v, c in zip(omega_max, cap))
        omega_min = tuple(max(v, -c) for v, c in zip(omega_min, cap))
    return omega_min, omega_max


def _read_gain(rd: FieldReader, table: dict, key: str, where: str, default: float | None) -> float | None:
    """An estimator gain in (0, 1], or "auto" (None) for the robustness rule (docs/sensors.md, pcvcc.controller.robust_gain)."""
    value = table.get(key, "auto" if default is None else default)
    if value == "auto":
        return None
    gain = rd.number({key: value}, key, where)
    if gain == gain and not 0 < gain <= 1:
        rd.fail(f"{where}.{key}", f"must be in (0, 1] or \"auto\", got {value!r}")
    return gain


def _told_lag(rd: FieldReader, table: dict, where: str, n_omega: int, base: tuple[float, ...],
              key: str = "lag_s") -> tuple[float, ...]:
    """A per-servo value the law is told (the servo lags [s], their droop [rad/s]): a scalar for
    every channel, 2 + 2m entries, or { wheels = x, joints = x } (one for both wheels, one for
    every joint: what `pcvcc identify` writes, so that a config extending this one with an arm of
    another m still loads)."""
    value = table.get(key)
    if not isinstance(value, dict):
        return _per_channel(rd, table, key, where, n_omega, base if base else MISSING, nonneg=True) \
            if (key in table or base) else ()
    rd.unknown(value, f"{where}.{key}", {"wheels", "joints"})
    wheels = rd.number(value, "wheels", f"{where}.{key}", nonneg=True)
    joints = rd.number(value, "joints", f"{where}.{key}", nonneg=True)
    return (wheels,) * 2 + (joints,) * (n_omega - 2)


def _channel_readers(n_omega: int) -> dict[str, Any]:
    """The readers of the fields whose metadata names a kind (read_fields' `special`), for 2 + 2m
    = n_omega channels."""
    return {"per_channel": lambda rd, table, key, where, default: (   # () = none: no lag, no saturation
                _per_channel(rd, table, key, where, n_omega, nonneg=True) if key in table else ()),
            "per_servo": lambda rd, table, key, where, default: _told_lag(rd, table, where, n_omega, default, key),
            "pose_noise": _read_pose_noise, "gain": _read_gain}


def _read_pose_noise(rd: FieldReader, table: dict, key: str, where: str, default: Any) -> tuple[float, ...]:
    """The localiser's noise: 3 entries >= 0 (x_sp, y_sp [m], mu [rad])."""
    noise = rd.vector(table, key, where, default=default)
    if noise and (len(noise) != 3 or min(noise) < 0):
        rd.fail(f"{where}.{key}", f"needs 3 entries >= 0 (x_sp, y_sp [m], mu [rad]), got {list(noise)}")
    return noise


def _read_controller(rd: FieldReader, table: dict, where: str, n_omega: int, max_delay: int,
                     base: ControllerSettings | None = None) -> ControllerSettings:
    """What the law is told ([controller], or a plant's `controller` table over `base`): each
    field as ControllerSettings declares it, then what concerns two fields or the step."""
    base = base or ControllerSettings(lag_s=(0.0,) * n_omega)
    kw = read_fields(rd, table, where, ControllerSettings, base=base, special=_channel_readers(n_omega))
    if kw["delay_periods"] > max_delay:
        rd.fail(f"{where}.delay_periods", f"is {kw['delay_periods']}, but the step is generated for at most "
                                          f"controller.max_delay_periods = {max_delay}")
    noise = kw["pose_noise"]
    if kw["base_pose"] == "odometry" and noise and any(v > 0 for v in noise):
        rd.fail(f"{where}.pose_noise", "is a localiser's noise, but base_pose = \"odometry\" reads the pose from "
                                       "the wheels: give one or the other")
    if len(noise) != 3:   # reported here; the plants' controllers over this one are not told it again
        kw["pose_noise"] = base.pose_noise
    return ControllerSettings(**kw)


def _read_mujoco(rd: FieldReader, table: dict, where: str, period: float) -> MujocoSpec:
    """A MuJoCo plant's `mujoco` table (its keys checked by the caller's rd.table): every physics
    number as MujocoSpec declares it, and a timestep that divides the control period."""
    kw = read_fields(rd, table, where, MujocoSpec)
    spec = MujocoSpec(**kw)
    if kw["timestep"] > 0 and spec.substeps(period) is None:
        rd.fail(f"{where}.timestep", f"{kw['timestep']!r} s does not divide the control period {period:g} s "
                                     "into whole physics steps")
    return spec


def _read_plants(rd: FieldReader, plants_t: Any, n_omega: int, controller: ControllerSettings,
                 max_delay: int, period: float) -> dict[str, PlantSpec]:
    """The [plants.NAME] tables; `ideal` (today's exact plant) is always there."""
    if not isinstance(plants_t, dict):
        rd.fail("plants", f"must be a table of [plants.NAME] tables, got {plants_t!r}")
        plants_t = {}
    special = {**_channel_readers(n_omega), "ages": _read_ages, "dropout": _read_dropout, "expect": _read_expect}
    plants = {IDEAL: PlantSpec(name=IDEAL, description="the exact kinematic plant: fresh, exact measurements; "
                                                       "servos that follow at once", controller=controller)}
    for pname, pt in plants_t.items():
        where = f"plants.{pname}"
        if not isinstance(pt, dict):
            rd.fail(where, "must be a table")
            continue
        rd.unknown(pt, where, keys(PlantSpec, skip={"name"}))
        ctl_t = rd.table(pt, "controller", where, keys(ControllerSettings), required=False)
        kw = read_fields(rd, pt, where, PlantSpec, skip=_PLANT_OWN, special=special)
        physics = None
        if kw["kind"] == MUJOCO:
            physics = _read_mujoco(rd, rd.table(pt, "mujoco", where, keys(MujocoSpec), required=False),
                                   f"{where}.mujoco", period)
            for f in dataclasses.fields(PlantSpec):
                if "kinematic" in f.metadata and f.name in pt:
                    rd.fail(f"{where}.{f.name}", f"is the kinematic world's; {f.metadata['kinematic']} (what the law "
                                                 f"is told goes in {where}.controller)")
        elif "mujoco" in pt:
            rd.fail(f"{where}.mujoco", f"is the physics of a MuJoCo plant; this plant's kind is {kw['kind']!r} "
                                       "(set kind = \"mujoco\")")
        oldest = max(kw["age_periods"] or (kw["delay_periods"],))
        if kw["age_known"] and oldest > max_delay:
            rd.fail(f"{where}.age_known", f"tells the step ages of up to {oldest} periods, but it is "
                                          f"generated for at most controller.max_delay_periods = {max_delay}")
        plants[pname] = PlantSpec(
            name=pname, description=rd.string(pt, "description", where, default=pname),
            controller=_read_controller(rd, ctl_t, f"{where}.controller", n_omega, max_delay, controller),
            mujoco=physics, **kw)
    return plants


def _read_expect(rd: FieldReader, pt: dict, key: str, where: str, default: Any) -> tuple[str, ...]:
    """A plant's `expect`: a word or a list of distinct ones (() when not given); which words are
    fault bits is the controller's to say, checked by the runs that read it (pcvcc.runs.expect)."""
    if key not in pt:
        return ()
    raw = pt[key]
    words = [raw] if isinstance(raw, str) else raw
    if not isinstance(words, list) or not words or not all(isinstance(w, str) and w for w in words) \
            or len(set(words)) != len(words):
        rd.fail(f"{where}.{key}", f"must be a word or a non-empty list of distinct ones (\"fault\", \"off-path\" or "
                                  f"fault bits by name), got {raw!r}")
        return ()
    return tuple(words)


def _read_ages(rd: FieldReader, pt: dict, key: str, where: str, default: Any) -> tuple[int, ...]:
    """A plant's `age_periods = [a, b]`: whole numbers 0 <= a <= b (() when not given)."""
    if key not in pt:
        return ()
    if "delay_periods" in pt:
        rd.fail(f"{where}.age_periods", "and delay_periods both say how old a reading is: give one")
    vec = rd.vector(pt, "age_periods", where)
    if vec and (len(vec) != 2 or not all(v.is_integer() and v >= 0 for v in vec) or vec[0] > vec[1]):
        rd.fail(f"{where}.age_periods", f"needs [a, b], whole numbers of periods 0 <= a <= b, got {list(vec)}")
        return ()
    return tuple(int(v) for v in vec)


def _read_dropout(rd: FieldReader, pt: dict, key: str, where: str, default: Any) -> Dropout | None:
    """A plant's `dropout = { every = N, periods = [a, b] }`: 1 <= a <= b, N >= b + 1."""
    if key not in pt:
        return None
    dt = rd.table(pt, "dropout", where, keys(Dropout))
    dw = f"{where}.dropout"
    every = read_fields(rd, dt, dw, Dropout, skip={"periods"})["every"]
    vec = rd.vector(dt, "periods", dw)
    if vec and (len(vec) != 2 or not all(v.is_integer() and v >= 1 for v in vec) or vec[0] > vec[1]):
        rd.fail(f"{dw}.periods", f"needs [a, b], whole numbers of periods 1 <= a <= b, got {list(vec)}")
        return None
    if not vec:
        return None
    if every < vec[1] + 1:
        rd.fail(f"{dw}.every", f"is {every}, but a dropout lasts up to {int(vec[1])} periods: every must be at "
                               f"least {int(vec[1]) + 1} (a fresh reading between dropouts)")
        return None
    return Dropout(every=every, periods=(int(vec[0]), int(vec[1])))


def _read_initial(rd: FieldReader, table: dict, where: str, m: int, infos: dict[str, ArmInfo],
                  base: Initial | None = None, base_table: dict | None = None) -> Initial:
    """An [initial] table; a task's own falls back, key by key, on the top-level one (`base`).

    Each arm's start is theta_X (joint angles [rad], inside the URDF limits) or hand_X (the
    end-effector point [m] in the arm's base frame, kept as written with the posture seed_X [rad]
    it prefers, given here or in the top-level table: the task that starts there solves it when
    it is set up, pcvcc.config.starts, so that a target one arm cannot reach refuses only the
    tasks that start from it).
    """
    dflt = (lambda k: MISSING) if base is None else (lambda k: getattr(base, k))  # noqa: E731
    poses: dict[str, Any] = {}
    for side, x in _SIDES:
        theta_key, hand_key, seed_key = f"theta_{x}", f"hand_{x}", f"seed_{x}"
        poses[hand_key], poses[seed_key] = (), None
        use_hand = hand_key in table
        if theta_key in table and hand_key in table:
            # A task's start may give both, in the file that declares the arms (sim.toml): the
            # angles are for those arms, the hand target for any other arm that inherits the task
            # (angles written for a Sawyer mean nothing on another arm; a point in front of it does)
            theta_file, arm_file = rd.origin(f"{where}.{theta_key}"), rd.origin(f"arms.{side}.urdf")
            if base is None or rd.origin(f"{where}.{hand_key}") != theta_file:
                rd.fail(where, f"gives both {theta_key} and {hand_key}; give one start per arm")
                poses[theta_key] = ()
                continue
            use_hand = theta_file != arm_file
        if use_hand:
            for seed_table, seed_where in ((table, where), (base_table or {}, "initial")):
                if seed_key in seed_table:   # the preferred posture: this table's seed, else the top level's
                    poses[seed_key] = _joints(rd, seed_table, seed_key, seed_where, m)
                    break
            poses[hand_key], poses[theta_key] = _point(rd, table, hand_key, where), ()
        elif theta_key in table:
            theta = _joints(rd, table, theta_key, where, m)
            if theta:
                _check_limits(rd, f"{where}.{theta_key}", theta, infos[side])
            poses[theta_key] = theta
        elif base is None:
            rd.fail(f"{where}.{theta_key}", f"missing value (give {theta_key} [rad] or {hand_key} [m])")
            poses[theta_key] = ()
        else:
            for key in (theta_key, hand_key, seed_key):
                poses[key] = dflt(key)
    return Initial(**poses, **read_fields(rd, table, where, Initial, base=base, skip=poses))   # mu, x_sl, y_sl


def _point(rd: FieldReader, table: dict, key: str, where: str) -> tuple[float, ...]:
    vec = rd.vector(table, key, where)
    if vec and len(vec) != 3:
        rd.fail(f"{where}.{key}", f"has {len(vec)} entries, needs 3 (x, y, z [m] in the arm's base frame)")
        return ()
    return vec


def _check_limits(rd: FieldReader, where: str, theta: tuple[float, ...], info: ArmInfo) -> None:
    """Report every joint of `theta` outside its URDF limits, in one line."""
    out = [f"joint '{name}' = {v:g} rad is outside its range [{lo:g}, {hi:g}]"
           for name, v, lo, hi in zip(info.joint_names, theta, info.lower, info.upper) if not lo <= v <= hi]
    if out:
        rd.fail(where, "; ".join(out) + " (URDF limits, rad)")


def _joints(rd: FieldReader, table: dict, key: str, where: str, m: int, default: Any = MISSING) -> tuple[float, ...]:
    vec = rd.vector(table, key, where, default=default)
    if vec and len(vec) != m:
        rd.fail(f"{where}.{key}", f"has {len(vec)} entries, the arms have m = {m} joints")
        return ()
    return vec


def _target_joints(rd: FieldReader, tg: dict, key: str, where: str, m: int,
                   start: tuple[float, ...]) -> tuple[tuple[float, ...], tuple[float, ...] | None]:
    """A joint target: "initial" (the start angles), one number for every joint, m numbers, or
    {offset = number or m numbers} from the start angles; sizes follow m unless m are given.
    Returns the target and, for one given from a start not yet solved (start ()), its offset
    from that start (else None)."""
    value = tg.get(key, MISSING)
    if value == "initial":
        return (start, None) if start else ((), (0.0,) * m)
    if isinstance(value, dict):
        rd.unknown(value, f"{where}.{key}", {"offset"})
        off = _joint_values(rd, value, "offset", f"{where}.{key}", m)
    else:
        return _joint_values(rd, tg, key, where, m), None
    if not start:
        return (), off
    return (tuple(s + o for s, o in zip(start, off)) if off else ()), None


def _joint_values(rd: FieldReader, table: dict, key: str, where: str, m: int) -> tuple[float, ...]:
    """One number for every joint, or m numbers."""
    value = table.get(key, MISSING)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return rd.vector({key: [value] * m}, key, where)
    return _joints(rd, table, key, where, m)


def _read_tasks(rd: FieldReader, st: _Structure, m: int, infos: dict[str, ArmInfo]) -> dict[str, Task]:
    base_initial = _read_initial(rd, st.initial, "initial", m, infos)
    tasks_t = st.tasks
    if not isinstance(tasks_t, dict) or not tasks_t:
        rd.fail("tasks", "needs at least one [tasks.NAME] table")
        tasks_t = {}
    tasks: dict[str, Task] = {}
    for tname, tt in tasks_t.items():
        where = f"tasks.{tname}"
        if not isinstance(tt, dict):
            rd.fail(where, "must be a table")
            continue
        rd.unknown(tt, where, keys(Task, skip={"name"}))
        path_spec = _read_path(rd, rd.table(tt, "path", where, keys(PathSpec)), f"{where}.path")
        gains = Gains(**read_fields(rd, rd.table(tt, "gains", where, keys(Gains)), f"{where}.gains", Gains,
                                    base=st.gains))
        it = rd.table(tt, "initial", where, _INITIAL, required=False)
        initial = _read_initial(rd, it, f"{where}.initial", m, infos, base_initial, st.initial)
        tg = rd.table(tt, "target", where, keys(Target, skip={"offset_lp", "offset_rp"}))
        tw = f"{where}.target"
        theta_lp, offset_lp = _target_joints(rd, tg, "theta_lp", tw, m, initial.theta_l)
        theta_rp, offset_rp = _target_joints(rd, tg, "theta_rp", tw, m, initial.theta_r)
        target = Target(**read_fields(rd, tg, tw, Target, skip=_JOINT_TARGETS), theta_lp=theta_lp, theta_rp=theta_rp,
                        offset_lp=offset_lp, offset_rp=offset_rp)
        description = rd.string(tt, "description", where, default=tname)
        tasks[tname] = Task(
            name=tname, description=description, path=path_spec, gains=gains, target=target, initial=initial,
            **read_fields(rd, tt, where, Task, skip={"name", "description", "path", "gains", "target", "initial"}))
        if path_spec.kind == "none" and tasks[tname].solver == "tracking":
            rd.fail(where, "solver 'tracking' needs a path (path.kind 'ok', 'hexagon', 'waypoints' or 'csv')")
    return tasks


def _read_path(rd: FieldReader, pth: dict, pw: str) -> PathSpec:
    """A task's path table: the paper's shapes by their parameters, or the user's own from
    waypoints or a recorded CSV file (_read_waypoints, _read_csv). A key applies to the path kinds
    its metadata's `paths` names (kind and scale to all)."""
    def one(key: str) -> Any:   # a field read apart, since whether it applies depends on the kind
        return read_fields(rd, pth, pw, PathSpec, skip=keys(PathSpec, skip={key}))[key]

    kind = one("kind")
    if kind in PATH_KINDS:
        own = {f.name for f in dataclasses.fields(PathSpec) if kind in f.metadata.get("paths", PATH_KINDS)}
        for key in sorted(set(pth) - own):
            rd.fail(f"{pw}.{key}", f"does not apply to a {kind!r} path (its keys: {', '.join(sorted(own))})")
    kw: dict[str, Any] = {}
    if kind == "waypoints":
        kw["interp"] = one("interp")
        for x in ("l", "r"):
            kw[x] = _read_waypoints(rd, pth, x, pw)
    elif kind == "csv":
        kw["interp"] = "spline"
        kw["file"] = rd.string(pth, "file", pw)
        if kw["file"]:
            kw["l"], kw["r"] = _read_csv(rd, kw["file"], f"{pw}.file")
    return PathSpec(kind=kind, **kw, **read_fields(rd, pth, pw, PathSpec, skip={"kind", "interp", "l", "r", "file"}))


def _path_rows_problem(rows: list[tuple[float, ...]], name: str) -> str | None:
    """What is wrong with a hand's rows (t, x, y, z) beyond their shape, naming the row with
    `name(i)`: the first must be t = 0 at offset 0, and t must increase."""
    if rows[0] != (0.0, 0.0, 0.0, 0.0):
        return f"{name(0)} is {list(rows[0])}; the first must be [0, 0, 0, 0] (t = 0 s, offset 0 m from the start)"
    for i in range(1, len(rows)):
        if not rows[i][0] > rows[i - 1][0]:
            return f"{name(i)} at t = {rows[i][0]:g} s is not after {name(i - 1)} at t = {rows[i - 1][0]:g} s " \
                   "(t must increase)"
    return None


def _read_waypoints(rd: FieldReader, pth: dict, x: str, pw: str) -> tuple[tuple[float, ...], ...]:
    """One hand's waypoints [[t, x, y, z], ...]: t [s] increasing from 0, offsets [m] from the
    hand's start in the world frame, the first 0."""
    where = f"{pw}.{x}"
    value = pth.get(x, MISSING)
    hand = "left" if x == "l" else "right"
    if value is MISSING:
        rd.fail(where, f"missing: the {hand} hand's waypoints [[t, x, y, z], ...] (give both hands', "
                       "[[0, 0, 0, 0]] for a hand that stays still)")
        return ()
    if not isinstance(value, list) or not value:
        rd.fail(where, f"must be a list of waypoints [t, x, y, z], got {value!r}")
        return ()
    rows = []
    for i, row in enumerate(value):
        if not (isinstance(row, list) and len(row) == 4 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row)):
            rd.fail(where, f"waypoint {i + 1} must be 4 finite numbers [t [s], x, y, z [m]], got {row!r}")
            return ()
        rows.append(tuple(float(v) for v in row))
    problem = _path_rows_problem(rows, lambda i: f"waypoint {i + 1}")
    if problem:
        rd.fail(where, problem)
        return ()
    return tuple(rows)


def _read_csv(rd: FieldReader, text: str, where: str) -> tuple[tuple[tuple[float, ...], ...], ...]:
    """A recorded path: a CSV file with a header naming the columns t, l_x, l_y, l_z, r_x, r_y,
    r_z (in any order, others ignored), one row per sample, relative to the config file that
    names it. Returns both hands' rows (t, x, y, z); () after reporting the first problem, which
    names the file and its line."""
    origin = rd.origin(where) or rd.path
    path = resolve_path(text, origin.parent if origin is not None else Path.cwd())
    name = display_name(path)
    if not path.is_file():
        rd.fail(where, f"file not found: {path}")
        return (), ()
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:   # a spreadsheet's BOM is no column name
            lines = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        rd.fail(where, f"{name} cannot be read as CSV: {' '.join(str(exc).split())}")
        return (), ()
    header = [c.strip() for c in lines[0]] if lines else []
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        rd.fail(where, f"{name} line 1: the header has no column {', '.join(missing)} (needs "
                       f"{', '.join(CSV_COLUMNS)})")
        return (), ()
    cols = [header.index(c) for c in CSV_COLUMNS]
    data = []
    for n, line in enumerate(lines[1:], start=2):
        if not any(cell.strip() for cell in line):
            continue   # a blank line (a trailing newline, say)
        short = [c for c, j in zip(CSV_COLUMNS, cols) if j >= len(line)]
        if short:
            rd.fail(where, f"{name} line {n} is short: {len(line)} of the header's {len(header)} columns, "
                           f"no {', '.join(short)}")
            return (), ()
        row = []
        for c, j in zip(CSV_COLUMNS, cols):
            cell = line[j].strip()
            try:
                v = float(cell)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                rd.fail(where, f"{name} line {n}: {c} = {cell!r} is not a finite number")
                return (), ()
            row.append(v)
        data.append((n, tuple(row)))
    if len(data) < 2:
        rd.fail(where, f"{name} has {len(data)} row{'s' * (len(data) != 1)} of samples, needs at least 2 "
                       "(t = 0 and a later one)")
        return (), ()
    hands = tuple(tuple((row[0],) + row[k:k + 3] for _, row in data) for k in (1, 4))
    for hand in hands:
        problem = _path_rows_problem(list(hand), lambda i: f"line {data[i][0]}")
        if problem:
            rd.fail(where, f"{name} {problem}")
            return (), ()
    return hands


def load_campaign(config: Config, overrides: dict[str, Any] | None = None) -> Campaign:
    """The campaign of `config`: its file's [campaign] table (through `extends`), each key of
    `overrides` (the command line's --KEY options, None for one not given) replacing the file's.
    The table's own axes are one grid, each [campaign.grids.NAME] another; an axis given on the
    command line leaves the named grids out, and the `grid` override (--grid) keeps only those named.

    Raises:
        ConfigError: one line naming every invalid key (the table's, or the option's) and value.
    """
    data, _, origins = read_toml_with_origins(resolve_path(config.source, Path.cwd()))
    rd = FieldReader(config.source, resolve_path(config.source, Path.cwd()), origins)
    table = rd.table(data, "campaign", "", keys(Campaign), required=False)
    given = {k: v for k, v in (overrides or {}).items() if v is not None}
    values = {**table, **{k: v for k, v in given.items() if k != "grid"}}
    where = {k: (f"--{k.replace('_', '-')}" if k in given else f"campaign.{k}") for k in keys(Campaign)}
    task = values.get("task", default_of(Campaign, "task"))
    if not isinstance(task, str) or task not in config.tasks:
        rd.fail(where["task"], f"unknown task {task!r} (allowed: {', '.join(sorted(config.tasks))})")
    axes = _grid_axes(rd, config, values, where)
    expect = _grid_expect(rd, values, "campaign.expect", axes)   # the campaign's own grid's (the file's or the options')
    grids_t = table.get("grids", {})
    if not isinstance(grids_t, dict):
        rd.fail("campaign.grids", f"must be a table of [campaign.grids.NAME] tables, got {grids_t!r}")
        grids_t = {}
    grids = []
    for gname, gt in grids_t.items():
        gw = f"campaign.grids.{gname}"
        if not isinstance(gt, dict):
            rd.fail(gw, "must be a table of axes")
            continue
        rd.unknown(gt, gw, keys(Grid))
        g_axes = _grid_axes(rd, config, gt, {k: f"{gw}.{k}" for k in keys(Grid)})
        grids.append((gname, Grid(**g_axes, expect=_grid_expect(rd, gt, f"{gw}.expect", g_axes))))
    if any(k in given for k in keys(Grid)):
        grids = []   # the command line says the grid
    chosen = given.get("grid")
    if chosen is not None:
        chosen = chosen if isinstance(chosen, (list, tuple)) else [chosen]
        unknown = [str(g) for g in chosen if g not in dict(grids_t)]
        if unknown:
            rd.fail("--grid", f"unknown grid {', '.join(unknown)} (allowed: {', '.join(grids_t) or 'none'})")
        grids = [(n, g) for n, g in grids if n in chosen]
        axes = {k: (v if any(k2 in given for k2 in keys(Grid)) else None) for k, v in axes.items()}
    seeds = values.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            rd.fail(where["seeds"], f"must be a whole number >= 1 (seeds 1 .. N) or a list of seeds, got {seeds!r}")
        seeds = tuple(range(1, max(seeds, 1) + 1))
    else:
        seeds = _grid_axis(rd, values, "seeds", where["seeds"], True, 0, None,
                           "seeds (or a whole number N >= 1: seeds 1 .. N)") or (1,)
    steps = values.get("steps")
    if steps is not None:
        periods = config.periods(task) if task in config.tasks else None
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1 or (periods and steps > periods):
            rd.fail(where["steps"], f"must be a whole number of periods from 1 to the task's "
                                    f"{periods or 'periods'}, got {steps!r}")
    if not rd.problems and not Grid(**axes).varied and not grids:
        rd.fail("campaign", "has no axis to vary: give one in [campaign], a [campaign.grids.NAME] or an option")
    if rd.problems:   # one line, each problem naming its key (campaign.KEY) or option (--KEY)
        raise ConfigError(f"invalid campaign in {config.source}: {'; '.join(rd.problems)}", value=rd.problems)
    return Campaign(task=task, seeds=tuple(seeds), steps=steps, grids=tuple(grids), expect=expect, **axes)


def _grid_expect(rd: FieldReader, values: dict, where: str, axes: dict[str, tuple | None]) -> GridExpect | None:
    """A grid's `expect` table (GridExpect), checked against the grid's axes: `twin` names an
    axis the grid varies with a 0 among its values (the twins the rows are compared with),
    `within` a factor >= 1 (with `twin`, and only with it), `max_chatter` a chatter > 0 [rad/s]."""
    if "expect" not in values:
        return None
    raw = values["expect"]
    if not isinstance(raw, dict):
        rd.fail(where, f"must be a table {{ twin = AXIS, within = N, max_chatter = X }}, got {raw!r}")
        return None
    rd.unknown(raw, where, keys(GridExpect))
    twin, within, chatter = raw.get("twin"), raw.get("within"), raw.get("max_chatter")
    if twin is not None and (twin not in axes or axes[twin] is None or 0 not in axes[twin]):
        varied = [k for k, v in axes.items() if v is not None and 0 in v]
        rd.fail(f"{where}.twin", f"must name an axis this grid varies with a 0 among its values (its rows' twins), "
                                 f"got {twin!r} (allowed: {', '.join(varied) or 'none'})")
    if (twin is None) != (within is None):
        rd.fail(where, "twin and within go together: each row within N times its twin's max error")

    def number(v: Any) -> bool:
        return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)

    if within is not None and not (number(within) and within >= 1):
        rd.fail(f"{where}.within", f"must be a number >= 1 (a multiple of the twin's max error), got {within!r}")
    if chatter is not None and not (number(chatter) and chatter > 0):
        rd.fail(f"{where}.max_chatter", f"must be a number > 0 [rad/s], got {chatter!r}")
    return GridExpect(twin=twin, within=None if within is None else float(within),
                      max_chatter=None if chatter is None else float(chatter))


def _grid_axes(rd: FieldReader, config: Config, values: dict, where: dict) -> dict[str, tuple | None]:
    """The axes of one grid (Grid's fields whose metadata says `axis`), each checked."""
    axes = {}
    for f in dataclasses.fields(Grid):
        if "axis" not in f.metadata:
            continue
        whole, lo, hi, what = f.metadata["axis"]
        if f.name == "delay_periods":   # what the law is told must fit the step's history
            hi = config.max_delay_periods
        axes[f.name] = _grid_axis(rd, values, f.name, where[f.name], whole, lo, hi, what)
    if config.controller.base_pose == "odometry" and any(v > 0 for v in axes["pose_noise"] or ()):
        rd.fail(where["pose_noise"], "is a localiser's noise, but controller.base_pose = \"odometry\" reads the "
                                     "pose from the wheels")
    return axes


def _grid_axis(rd: FieldReader, values: dict, key: str, where: str, whole: bool, lo: float, hi: float | None,
               what: str) -> tuple | None:
    """One axis of the grid: a number or a non-empty list of distinct ones in [lo, hi] (whole
    numbers where `whole`); None when it is not given."""
    if key not in values:
        return None
    raw = values[key]
    entries = raw if isinstance(raw, (list, tuple)) else [raw]

    def fits(v: Any) -> bool:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return False
        if whole and not float(v).is_integer():
            return False
        return lo <= v and (hi is None or v <= hi)

    limits = f">= {lo}" if hi is None else f"from {lo} to {hi}"
    if not entries or not all(fits(v) for v in entries) or len(set(entries)) != len(entries):
        rd.fail(where, f"must be {what}: a {'whole ' if whole else ''}number or a non-empty list of distinct ones, "
                       f"each {limits}; got {raw!r}")
        return None
    return tuple(int(v) if whole else float(v) for v in entries)
