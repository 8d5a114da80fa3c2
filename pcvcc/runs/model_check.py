"""`pcvcc check-model`: what pcvcc made of the arms (m, the chain's joints and their limits, what
was locked, each task's start pose and where it puts the hands), the symbolic robot model
against Pinocchio's numeric kinematics and against finite differences along the nonholonomic
motion at seeded random states, and the kinematic pre-run of every task's path."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from pcvcc.config.schema import Config, Initial
from pcvcc.config.starts import solved_tasks
from pcvcc.model.arm_kinematics import route
from pcvcc.model.urdf import Arm, arm_model, inspect_arm
from pcvcc.runs.prerun import PreRun, prerun
from pcvcc.tasks.plant import Plant
from pcvcc.tasks.robots import initial_configuration, robot_for

FK_TOL = 1e-12
K_TOL = 1e-7


@dataclass
class ModelReport:
    """The model check. `ok` is the kinematics' verdict; the arms, start poses and pre-runs are
    for the reader (a refused path is refused again by `pcvcc run`)."""

    route: str
    samples: int
    fk_err: float
    k_err: float
    arms: str = ""
    starts: str = ""
    preruns: list[PreRun] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.fk_err <= FK_TOL and self.k_err <= K_TOL

    def text(self) -> str:
        mark = lambda good: "ok" if good else "FAIL"  # noqa: E731
        runs = "".join(f"\n  {p.text()}" for p in self.preruns)
        return (f"{self.arms}\n{self.starts}\n"
                f"kinematic pre-run of each task's path:{runs}\n"
                f"symbolic kinematics via {self.route}, {self.samples} seeded random states\n"
                f"  r vs Pinocchio numeric FK:           max error {self.fk_err:.2e} m "
                f"(tol {FK_TOL:g}) {mark(self.fk_err <= FK_TOL)}\n"
                f"  K vs finite differences of r(q(t)):  max error {self.k_err:.2e} "
                f"(tol {K_TOL:g}) {mark(self.k_err <= K_TOL)}")


def random_state(config: Config, rng: np.random.Generator) -> np.ndarray:
    """A random configuration q within the arms' joint limits (wide platform pose)."""
    # the URDF limits as the config holds them; a continuous joint (no limits) anywhere in one turn
    lo = np.where(np.isfinite(config.theta_min), config.theta_min, -np.pi)
    hi = np.where(np.isfinite(config.theta_max), config.theta_max, np.pi)
    m = config.m
    return np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-5, 5, 2),
                           rng.uniform(lo[:m], hi[:m]), rng.uniform(lo[m:], hi[m:])])


def k_fd_error(config: Config, q: np.ndarray, omega: np.ndarray, plant: Plant, eps: float = 1e-6) -> float:
    """|K omega - (r(q(eps)) - r(q(-eps))) / 2 eps|, q(t) integrated along q' = N(q) omega."""
    model = robot_for(config)
    fwd = plant.advance(q, omega, eps)
    bwd = plant.advance(q, -omega, eps)
    fd = (np.asarray(model.r(fwd)).ravel() - np.asarray(model.r(bwd)).ravel()) / (2 * eps)
    return float(np.max(np.abs(np.asarray(model.K(q)) @ omega - fd)))


def _vec(values, digits: int = 4) -> str:
    # round first, so that -1e-17 prints as 0.0000, not -0.0000
    return "[" + ", ".join(f"{round(float(v), digits) + 0.0:.{digits}f}" for v in values) + "]"


def arms_text(config: Config) -> str:
    """m, each arm's chain, its joints with their limits and velocity bounds, what is locked."""
    lines = [f"m = {config.m} joints per arm"]
    pf = config.platform
    mounts = {"left": (pf.x_l, pf.y_l, pf.z_m), "right": (pf.x_r, -pf.y_r, pf.z_m)}
    for k, (side, arm) in enumerate((("left", config.left), ("right", config.right))):
        info = inspect_arm(arm)
        lines.append(f"{side} arm: {Path(arm.urdf).name}, chain '{info.base}' -> '{info.frame}', mounted at "
                     f"{_vec(mounts[side], 3)} m, rpy {_vec(arm.mount_rpy, 3)} rad")
        lines.append(f"  {'joint':24s} {'lower [rad]':>12s} {'upper [rad]':>12s} {'URDF [rad/s]':>13s} "
                     f"{'bound [rad/s]':>16s}")
        for j, name in enumerate(info.joint_names):
            i = 2 + k * config.m + j
            kind = "  (continuous)" if info.continuous[j] else ""
            bound = f"[{config.omega_min[i]:.4g}, {config.omega_max[i]:.4g}]"
            lines.append(f"  {name:24s} {info.lower[j]:12.4f} {info.upper[j]:12.4f} {info.velocity[j]:13.4g} "
                         f"{bound:>16s}{kind}")
        held = ", ".join(f"{n} = {'neutral' if v is None else f'{v:g}'}" for n, v in info.locked)
        lines.append(f"  locked off the chain: {held or 'nothing'}")
    return "\n".join(lines)


def hand_in_base(arm: Arm, theta) -> np.ndarray:
    """The end-effector point in the arm's base frame at joint angles theta [m]."""
    chain = arm_model(arm)
    data = chain.model.createData()
    pin.framesForwardKinematics(chain.model, data, np.asarray(theta, dtype=float))
    return data.oMf[chain.frame_id].translation.copy()


def starts_text(config: Config) -> str:
    """Each distinct start pose, the tasks that use it, and where it puts the hands; a task
    whose start its arms cannot take says why (its run refuses it)."""
    solved, refused = solved_tasks(config)
    groups: list[tuple[Initial, list[str]]] = []
    for name, task in solved.items():
        for initial, names in groups:
            if initial == task.initial:
                names.append(name)
                break
        else:
            groups.append((task.initial, [name]))
    plant = Plant(config)
    lines = ["start poses (hands in each arm's base frame, then in the world):"]
    for initial, names in groups:
        world = plant.measure(initial_configuration(config, initial))
        lines.append(f"  {', '.join(names)}:")
        for k, (side, arm, theta, hand) in enumerate((("left", config.left, initial.theta_l, initial.hand_l),
                                                       ("right", config.right, initial.theta_r, initial.hand_r))):
            how = f" (solved for hand target {_vec(hand, 3)})" if hand else ""
            lines.append(f"    {side:5s} theta = {_vec(theta)} rad{how}")
            lines.append(f"          hand {_vec(hand_in_base(arm, theta))} m, world {_vec(world[3 * k:3 * k + 3])} m")
    lines += [f"  {name}: {why}" for name, why in refused.items()]
    return "\n".join(lines)


def check_model(config: Config, samples: int = 50, seed: int = 0) -> ModelReport:
    model = robot_for(config)
    plant = Plant(config, substeps=8)
    rng = np.random.default_rng(seed)
    fk_err = k_err = 0.0
    for _ in range(samples):
        q = random_state(config, rng)
        omega = rng.uniform(-1, 1, config.n_omega)
        fk_err = max(fk_err, float(np.max(np.abs(np.asarray(model.r(q)).ravel() - plant.measure(q)))))
        k_err = max(k_err, k_fd_error(config, q, omega, plant))
    return ModelReport(route=route(), samples=samples, fk_err=fk_err, k_err=k_err, arms=arms_text(config),
                       starts=starts_text(config),
                       preruns=[prerun(config, task) for task in solved_tasks(config)[0].values()])
