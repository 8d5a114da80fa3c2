"""`pcvcc check-model`: the symbolic robot model against Pinocchio's numeric kinematics and
against finite differences along the nonholonomic motion, at seeded random states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pcvcc.config.schema import Config
from pcvcc.model.arm_kinematics import route
from pcvcc.model.urdf import inspect_arm
from pcvcc.tasks.plant import Plant
from pcvcc.tasks.robots import robot_for

FK_TOL = 1e-12
K_TOL = 1e-7


@dataclass
class ModelReport:
    route: str
    samples: int
    fk_err: float
    k_err: float

    @property
    def ok(self) -> bool:
        return self.fk_err <= FK_TOL and self.k_err <= K_TOL

    def text(self) -> str:
        mark = lambda good: "ok" if good else "FAIL"  # noqa: E731
        return (f"symbolic kinematics via {self.route}, {self.samples} seeded random states\n"
                f"  r vs Pinocchio numeric FK:           max error {self.fk_err:.2e} m "
                f"(tol {FK_TOL:g}) {mark(self.fk_err <= FK_TOL)}\n"
                f"  K vs finite differences of r(q(t)):  max error {self.k_err:.2e} "
                f"(tol {K_TOL:g}) {mark(self.k_err <= K_TOL)}")


def random_state(config: Config, rng: np.random.Generator) -> np.ndarray:
    """A random configuration q within the arms' joint limits (wide platform pose)."""
    left = inspect_arm(config.left.urdf, config.left.frame)
    right = inspect_arm(config.right.urdf, config.right.frame)
    return np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-5, 5, 2),
                           rng.uniform(left.lower, left.upper), rng.uniform(right.lower, right.upper)])


def k_fd_error(config: Config, q: np.ndarray, omega: np.ndarray, plant: Plant, eps: float = 1e-6) -> float:
    """|K omega - (r(q(eps)) - r(q(-eps))) / 2 eps|, q(t) integrated along q' = N(q) omega."""
    model = robot_for(config)
    fwd = plant.advance(q, omega, eps)
    bwd = plant.advance(q, -omega, eps)
    fd = (np.asarray(model.r(fwd)).ravel() - np.asarray(model.r(bwd)).ravel()) / (2 * eps)
    return float(np.max(np.abs(np.asarray(model.K(q)) @ omega - fd)))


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
    return ModelReport(route=route(), samples=samples, fk_err=fk_err, k_err=k_err)
