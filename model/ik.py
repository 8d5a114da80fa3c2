"""Start poses from hand targets: joint angles that put an arm's end-effector point at a target.

A config may give a start pose as hand positions ([initial] hand_l, hand_r) instead of joint
angles. The angles are found here, when a task that starts there is set up (pcvcc.config.starts;
cached per arm and target): the posture nearest a preferred one
(the middle of each joint's limits, 0 for a continuous joint, or a configured seed) that puts the
point exactly on the target, keeps every joint LIMIT_MARGIN of its range inside its limits, and
keeps away from singular poses (a log-barrier on det(J J'), J the point's 3 x m Jacobian). The
search starts from the preferred posture and from a few seeded random ones, so the answer is
the same on every call.

When no posture reaches the target, the nearest reachable point says how far out of reach it is.
Angles in rad, lengths in m.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pcvcc.model.urdf import Arm, ArmModel, arm_model

REACH_TOL = 1e-9        # a target counts as reached within this [m]
LIMIT_MARGIN = 0.05     # share of a joint's range kept clear at each end, where the target allows [-]
SINGULAR_WEIGHT = 1e-2  # weight of -log det(J J') against the squared, range-normalised posture offset [-]
_STARTS = 8             # the preferred posture and 7 seeded random ones
_SEED = 14


@dataclass(frozen=True)
class HandSolution:
    """The answer for one hand target.

    Attributes:
        theta: the joint angles [rad] (the nearest posture found when not reached).
        reached: whether |p(theta) - target| <= REACH_TOL.
        distance: |p(theta) - target| [m]: how far out of reach the target is when not reached.
        point: p(theta), the end-effector point [m], in the arm's base frame.
        min_eig: the smallest eigenvalue of J J' at theta [m^2] (0 at a singular pose).
    """

    theta: np.ndarray
    reached: bool
    distance: float
    point: np.ndarray
    min_eig: float


def solve_hand(arm: Arm, target: tuple[float, float, float], *, seed: tuple[float, ...] | None = None,
               min_eig: float = 0.0) -> HandSolution:
    """Joint angles putting `arm`'s end-effector point on `target` (see the module docstring).

    Args:
        arm: the arm.
        target: the point [m], in the arm's base frame.
        seed: the preferred posture [rad] (default: the middle of the limits, 0 if continuous).
        min_eig: a posture whose J J' has a smaller eigenvalue [m^2] is not accepted.

    Returns:
        The solution; `reached` is False when no posture within the limits and above
        `min_eig` reaches the target (then theta and point are the nearest found).
    """
    chain = arm_model(arm)
    key = (tuple(float(v) for v in target), None if seed is None else tuple(float(v) for v in seed), float(min_eig))
    return _solve(chain, *key)


@functools.lru_cache(maxsize=256)
def _solve(chain: ArmModel, target: tuple[float, ...], seed: tuple[float, ...] | None,
           min_eig: float) -> HandSolution:
    from scipy.optimize import least_squares, minimize  # late: SciPy costs 0.4 s on every config load otherwise

    kin = _Kinematics(chain)
    goal = np.array(target)
    info = chain.info
    bounded = np.isfinite(info.lower) & np.isfinite(info.upper)
    preferred = np.where(bounded, (np.where(bounded, info.lower, 0) + np.where(bounded, info.upper, 0)) / 2, 0.0)
    if seed is not None:
        preferred = np.array(seed, dtype=float)
    half = np.where(bounded, (info.upper - info.lower) / 2, math.pi)
    hard_lo = np.where(bounded, info.lower, -np.inf)
    hard_hi = np.where(bounded, info.upper, np.inf)
    soft_lo = np.where(bounded, info.lower + 2 * LIMIT_MARGIN * half, preferred - math.pi)
    soft_hi = np.where(bounded, info.upper - 2 * LIMIT_MARGIN * half, preferred + math.pi)
    rng = np.random.default_rng(_SEED)
    starts = [np.clip(preferred, soft_lo, soft_hi)] + [rng.uniform(soft_lo, soft_hi) for _ in range(_STARTS - 1)]

    def cost(theta: np.ndarray) -> float:
        d = (theta - preferred) / half
        lam = np.linalg.eigvalsh(kin.gram(theta))
        return float(d @ d) - SINGULAR_WEIGHT * float(np.sum(np.log(np.maximum(lam, 1e-300))))

    def cost_grad(theta: np.ndarray) -> np.ndarray:
        step = 1e-7
        return np.array([(cost(theta + step * e) - cost(theta - step * e)) / (2 * step) for e in np.eye(len(theta))])

    best: tuple[float, np.ndarray] | None = None
    for x0 in starts:
        res = minimize(cost, x0, jac=cost_grad, method="SLSQP", bounds=list(zip(soft_lo, soft_hi)),
                       constraints=[dict(type="eq", fun=lambda th: kin.point(th) - goal, jac=kin.jacobian)],
                       options=dict(maxiter=200, ftol=1e-12))
        theta = kin.polished(res.x, goal, hard_lo, hard_hi)
        if theta is None or kin.min_eig(theta) < min_eig:
            continue
        c = cost(theta)
        if best is None or c < best[0]:
            best = (c, theta)
    if best is not None:
        return kin.solution(best[1], goal)

    # Not reached within the margins: try the whole range, then say how near the arm can come.
    nearest: HandSolution | None = None
    for x0 in starts:
        res = least_squares(lambda th: kin.point(th) - goal, x0, jac=kin.jacobian, bounds=(hard_lo, hard_hi),
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)
        theta = kin.polished(res.x, goal, hard_lo, hard_hi)
        if theta is not None and kin.min_eig(theta) >= min_eig:
            return kin.solution(theta, goal)
        sol = kin.solution(res.x, goal, reached=False)
        if nearest is None or sol.distance < nearest.distance:
            nearest = sol
    assert nearest is not None
    return nearest


class _Kinematics:
    """The end-effector point and its Jacobian of one arm, numeric (Pinocchio)."""

    def __init__(self, chain: ArmModel):
        self.model, self.data, self.frame = chain.model, chain.model.createData(), chain.frame_id

    def point(self, theta: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, np.ascontiguousarray(theta, dtype=float))
        return self.data.oMf[self.frame].translation.copy()

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        q = np.ascontiguousarray(theta, dtype=float)
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame, pin.LOCAL_WORLD_ALIGNED)[:3].copy()

    def gram(self, theta: np.ndarray) -> np.ndarray:
        J = self.jacobian(theta)
        return J @ J.T

    def min_eig(self, theta: np.ndarray) -> float:
        return float(np.linalg.eigvalsh(self.gram(theta))[0])

    def polished(self, theta: np.ndarray, goal: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
        """A few minimum-norm Newton steps onto the target; None unless it is reached within
        the hard limits."""
        theta = np.clip(theta, lo, hi)
        for _ in range(8):
            err = goal - self.point(theta)
            if np.linalg.norm(err) <= 1e-14:
                break
            theta = np.clip(theta + np.linalg.pinv(self.jacobian(theta)) @ err, lo, hi)
        return theta if np.linalg.norm(goal - self.point(theta)) <= REACH_TOL else None

    def solution(self, theta: np.ndarray, goal: np.ndarray, reached: bool = True) -> HandSolution:
        point = self.point(theta)
        theta = np.array(theta, dtype=float)
        theta.setflags(write=False)
        point.setflags(write=False)
        return HandSolution(theta=theta, reached=reached, distance=float(np.linalg.norm(point - goal)),
                            point=point, min_eig=self.min_eig(theta))
