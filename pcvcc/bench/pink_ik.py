"""pink (pin-pink), a QP-based differential IK library, on the same two arms and states.

What is modelled: one fixed-base Pinocchio model holding both arms (the config's two URDFs, the
left arm's base at the left mount point s_l and the right's at s_r, both turned by the platform
heading mu), 12 joint velocities. pink has no notion of the nonholonomic platform, so the
platform is frozen at the state's pose and the wheels get zero rates: pink's QP has 12
variables, not Eq. 12's 14, and no criterion term. Per period there are two position tasks (each
hand's frame, orientation cost 0, target orientation = the current one, so the task error is
exactly the position error), target r_p(t + h) (what the hand must reach by the end of the
hold), gain 1, velocity limits set to the config's |omega| bound, pink's default configuration
and velocity limits, and the daqp backend through qpsolvers.

The check of pink's answer: with no limit active, pink's QP (damping d = 1e-12) has the solution
v = J'(JJ' + d I)^-1 (-e) / h, with J and e the position rows of pink's own task Jacobians and
errors (pink linearises the SE(3) log, so this is not exactly the position-only minimum norm);
pink's v is compared with it at `qp.ANSWER_TOL` (by the caller).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pcvcc.bench.states import BenchStates
from pcvcc.config.schema import Config
from pcvcc.model.urdf import frame_index
from pcvcc.tasks.plant import Plant

PINK_SOLVER = "daqp"
DAMPING = 1e-12


def available() -> str | None:
    """None when pink and its QP backend can run, else why not."""
    for module, dist in (("pink", "pin-pink"), ("qpsolvers", "qpsolvers"), (PINK_SOLVER, PINK_SOLVER)):
        if importlib.util.find_spec(module) is None:
            return f"{dist} not installed (pip install .[bench])"
    return None


def version() -> str:
    return f"pin-pink {importlib.metadata.version('pin-pink')} (qpsolvers {importlib.metadata.version('qpsolvers')}, " \
           f"{PINK_SOLVER} {importlib.metadata.version(PINK_SOLVER)})"


class TwoArms:
    """Both arms in one fixed-base Pinocchio model, the mounts movable with the platform pose."""

    def __init__(self, config: Config, omega_max: np.ndarray):
        self.m = config.m
        pf = config.platform
        self._offsets = (np.array([pf.x_l, pf.y_l, pf.z_m]), np.array([pf.x_r, -pf.y_r, pf.z_m]))
        arms = [self._arm(config.left.urdf, "left_"), self._arm(config.right.urdf, "right_")]
        model = pin.Model()
        self.roots = []
        for arm in arms:
            model = pin.appendModel(model, arm, 0, pin.SE3.Identity())
            self.roots.append(model.njoints - arm.njoints + 1)
        self.root_placements = [pin.SE3(model.jointPlacements[j]) for j in self.roots]
        model.velocityLimit = np.asarray(omega_max, dtype=float).copy()
        self.model = model
        # by kind too (a link and a joint may share the hand's name), as the arms' own models do
        self.frames = [frame_index(model, prefix + arm.frame, arm.frame_type, Path(arm.urdf))
                       for prefix, arm in (("left_", config.left), ("right_", config.right))]

    @staticmethod
    def _arm(urdf, prefix: str) -> pin.Model:
        arm = pin.buildModelFromUrdf(str(urdf))
        for i in range(1, arm.njoints):
            arm.names[i] = prefix + arm.names[i]
        for i in range(1, len(arm.frames)):
            frame = arm.frames[i]
            frame.name = prefix + frame.name
            arm.frames[i] = frame
        return arm

    def place(self, q: np.ndarray) -> None:
        """Put both arm bases where the platform pose (x_sp, y_sp, mu) of q puts the mounts."""
        c, s = np.cos(q[2]), np.sin(q[2])
        B = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        base = np.array([q[0], q[1], 0.0])
        for j, placement, offset in zip(self.roots, self.root_placements, self._offsets):
            self.model.jointPlacements[j] = pin.SE3(B, base + B @ offset) * placement

    def joints(self, q: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(q[5:5 + 2 * self.m])


@dataclass
class PinkRun:
    """pink over the states, open loop (each state on its own).

    Attributes:
        ns: per-call time of configuration update + targets + solve_ik [ns].
        v: pink's joint velocities (N x 2m) [rad/s].
        errors: max |v - v_ref| per state (NaN where a limit is active and there is no closed form).
        relative: errors / max |v_ref| per state.
        limit_active: states where some |v| reached the velocity limit.
    """

    ns: np.ndarray
    v: np.ndarray
    errors: np.ndarray
    relative: np.ndarray
    limit_active: np.ndarray


def _tasks(arms: TwoArms):
    import pink

    return [pink.tasks.FrameTask(arms.model.frames[f].name, position_cost=1.0, orientation_cost=0.0, gain=1.0)
            for f in arms.frames]


def _solve(arms: TwoArms, configuration, tasks, targets: np.ndarray, h: float) -> np.ndarray:
    import pink

    for task, frame, target in zip(tasks, arms.frames, targets.reshape(2, 3)):
        current = configuration.data.oMf[frame]
        task.set_target(pin.SE3(current.rotation, target))
    return pink.solve_ik(configuration, tasks, h, solver=PINK_SOLVER, damping=DAMPING, safety_break=False)


def _min_norm(configuration, tasks, h: float) -> np.ndarray:
    """The solution of pink's QP when no limit is active, in closed form from pink's own task
    Jacobians and errors (position rows; gain 1, unit position cost, orientation cost 0)."""
    J = np.vstack([task.compute_jacobian(configuration)[:3] for task in tasks])
    e = np.concatenate([task.compute_error(configuration)[:3] for task in tasks])
    return J.T @ np.linalg.solve(J @ J.T + DAMPING * np.eye(len(e)), -e) / h


def run_open_loop(states: BenchStates, omega_max: np.ndarray) -> PinkRun:
    """One pink solve per state, each from the state's configuration, target r_p(t + h)."""
    import pink

    arms = TwoArms(states.setup.config, omega_max[2:])
    tasks = _tasks(arms)
    path = states.setup.path
    targets = np.asarray(path.map(states.n)(states.t[None, :] + states.h)[0]).T
    configuration = pink.Configuration(arms.model, arms.model.createData(), arms.joints(states.q[0]))
    n = states.n
    ns = np.zeros(n, dtype=np.int64)
    v = np.zeros((n, 2 * arms.m))
    err = np.full(n, np.nan)
    rel = np.full(n, np.nan)
    limit = np.zeros(n, dtype=bool)
    clock = time.perf_counter_ns
    for i in range(n):
        arms.place(states.q[i])
        theta = arms.joints(states.q[i])
        t0 = clock()
        configuration.update(theta)
        vi = _solve(arms, configuration, tasks, targets[i], states.h)
        t1 = clock()
        ns[i], v[i] = t1 - t0, vi
        limit[i] = bool(np.any(np.abs(vi) >= arms.model.velocityLimit - 1e-9))
        if not limit[i]:
            v_ref = _min_norm(configuration, tasks, states.h)
            err[i] = np.abs(vi - v_ref).max()
            rel[i] = err[i] / max(np.abs(v_ref).max(), 1e-300)
    return PinkRun(ns=ns, v=v, errors=err, relative=rel, limit_active=limit)


def run_closed_loop(states: BenchStates, omega_max: np.ndarray) -> np.ndarray:
    """pink driving the arms over the states' time span from the first state, the platform
    frozen there (wheel rates 0), through the Python plant. Returns |r_p - r| per period [m]."""
    import pink

    config = states.setup.config
    arms = TwoArms(config, omega_max[2:])
    tasks = _tasks(arms)
    plant = Plant(config)
    q = states.q[0].copy()
    arms.place(q)
    configuration = pink.Configuration(arms.model, arms.model.createData(), arms.joints(q))
    err = np.zeros(states.n)
    for i in range(states.n):
        t = states.t[0] + i * states.h
        r_p = np.asarray(states.setup.path(t)[0]).ravel()
        err[i] = np.linalg.norm(r_p - plant.measure(q))
        if i + 1 < states.n:
            configuration.update(arms.joints(q))
            target = np.asarray(states.setup.path(t + states.h)[0]).ravel()
            v = _solve(arms, configuration, tasks, target, states.h)
            q = plant.advance(q, np.r_[0.0, 0.0, v], states.h)
    return err


def check_model(states: BenchStates) -> float:
    """max |r(q) - pink model's hand points| over the states [m]: the merged model is the robot's."""
    arms = TwoArms(states.setup.config, np.ones(2 * states.setup.config.m))
    data = arms.model.createData()
    worst = 0.0
    for i in range(0, states.n, max(1, states.n // 50)):
        arms.place(states.q[i])
        pin.framesForwardKinematics(arms.model, data, arms.joints(states.q[i]))
        r = np.concatenate([data.oMf[f].translation for f in arms.frames])
        worst = max(worst, float(np.abs(r - states.r[i]).max()))
    return worst
