"""Tests of pcvcc.model.ik: start poses from hand targets, inside the limits, away from singular
poses, near the preferred posture; an unreachable target says how far out of reach it is."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pcvcc.model import URDF_DIR
from pcvcc.model.ik import LIMIT_MARGIN, REACH_TOL, solve_hand
from pcvcc.model.urdf import Arm, arm_model

SAWYER = Arm(URDF_DIR / "sawyer6.urdf", "hand")


@pytest.fixture(scope="module")
def panda(robots) -> Arm:
    return Arm(robots / "panda_description/urdf/panda.urdf", "panda_hand_tcp")


@pytest.fixture(scope="module")
def kinova(robots) -> Arm:
    return Arm(robots / "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector")


def _point(arm: Arm, theta) -> np.ndarray:
    chain = arm_model(arm)
    data = chain.model.createData()
    pin.framesForwardKinematics(chain.model, data, np.asarray(theta, dtype=float))
    return data.oMf[chain.frame_id].translation


def test_the_paper_start_is_found_again_from_its_hand_position():
    target = _point(SAWYER, [0.0, -0.67, 0.0, 1.3, 0.0, 0.5])
    sol = solve_hand(SAWYER, tuple(target), min_eig=1e-3)
    assert sol.reached and sol.distance <= REACH_TOL
    np.testing.assert_allclose(_point(SAWYER, sol.theta), target, rtol=0, atol=1e-12)


@pytest.mark.parametrize("target", [(0.5, 0.0, 0.3), (0.4, -0.3, 0.6), (0.3, 0.4, 0.1)])
def test_targets_are_reached_inside_the_limits_away_from_singular_poses(kinova, panda, target):
    for arm in (panda, kinova):
        info = arm_model(arm).info
        sol = solve_hand(arm, target, min_eig=1e-3)
        assert sol.reached, (arm.frame, target, sol.distance)
        np.testing.assert_allclose(_point(arm, sol.theta), target, rtol=0, atol=1e-12)
        bounded = np.isfinite(info.lower)
        margin = LIMIT_MARGIN * (info.upper - info.lower)[bounded]
        assert np.all(sol.theta[bounded] >= info.lower[bounded] + margin - 1e-9)
        assert np.all(sol.theta[bounded] <= info.upper[bounded] - margin + 1e-9)
        assert sol.min_eig >= 1e-2   # well clear of the 1e-3 floor asked for


def test_the_posture_is_the_one_nearest_the_preferred_posture(panda):
    target = (0.5, 0.0, 0.3)
    mid = solve_hand(panda, target)
    info = arm_model(panda).info
    half = (info.upper - info.lower) / 2
    centre = (info.upper + info.lower) / 2
    # a seed elsewhere gives another posture on the same target, nearer that seed
    seed = tuple(np.array(mid.theta) + np.array([0.6, 0.0, -0.6, 0.0, 0.5, 0.0, 0.4]))
    other = solve_hand(panda, target, seed=seed)
    assert other.reached and np.linalg.norm(other.theta - mid.theta) > 0.1
    assert np.linalg.norm(other.theta - seed) < np.linalg.norm(mid.theta - seed)
    assert np.linalg.norm((mid.theta - centre) / half) < np.linalg.norm((other.theta - centre) / half)


def test_an_unreachable_target_reports_the_nearest_point_and_the_distance(panda):
    sol = solve_hand(panda, (1.5, 0.0, 0.3))
    assert not sol.reached
    # the nearest point is the arm at full stretch towards the target, about 0.95 m from its shoulder
    shoulder = np.array([0.0, 0.0, 0.333])
    assert np.linalg.norm(sol.point - shoulder) == pytest.approx(0.947, abs=0.01)
    assert sol.distance == pytest.approx(np.linalg.norm(np.array([1.5, 0.0, 0.3]) - sol.point), abs=1e-12)
    assert sol.distance == pytest.approx(0.553, abs=0.01)


def test_continuous_joints_may_take_any_angle(kinova):
    info = arm_model(kinova).info
    sol = solve_hand(kinova, (0.0, 0.5, 0.5), seed=(4.0, 2.5, 2.5, 4.0, 2.5, 4.0))
    assert sol.reached and info.continuous[0]
    assert sol.theta[0] > np.pi   # near its seed, beyond a half turn: the angle is not wrapped
