"""The symbolic robot model (Eqs. 5-11) against Pinocchio, finite differences and the paper's
closed form."""

from __future__ import annotations

import numpy as np
import pytest

from pcvcc.config import load_config
from pcvcc.model import platform as plat
from pcvcc.model.robot import build_robot
from pcvcc.tasks.robots import initial_configuration
from pcvcc.runs.model_check import k_fd_error, random_state
from pcvcc.tasks.plant import Plant

N_STATES = 100


def _dB(mu: float) -> np.ndarray:
    c, s = np.cos(mu), np.sin(mu)
    return np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])


def test_r_equals_pinocchio_numeric_measurement_at_random_states(config, robot):
    plant = Plant(config)
    rng = np.random.default_rng(1)
    worst = max(np.max(np.abs(np.asarray(robot.r(q)).ravel() - plant.measure(q)))
                for q in (random_state(config, rng) for _ in range(N_STATES)))
    assert worst < 1e-12


def test_K_equals_finite_differences_along_nonholonomic_motion(config, robot):
    plant = Plant(config, substeps=8)
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(N_STATES):
        q = random_state(config, rng)
        omega = rng.uniform(-1.5, 1.5, config.n_omega)
        worst = max(worst, k_fd_error(config, q, omega, plant))
    assert worst < 1e-7


def test_K_is_6_by_14_for_two_six_joint_arms(config, robot):
    assert robot.m == 6
    assert robot.K.size_out(0) == (6, 14)
    assert robot.r.name_in() == ["q"] and robot.K.name_out() == ["K"]


def test_platform_columns_of_K_equal_closed_form_eqs_5_8_with_fixed_D(config, robot):
    pf = config.platform
    D = np.array([[-pf.r_w / (2 * pf.a), pf.r_w / (2 * pf.a)]])   # Eq. 3, the notes' fix
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = random_state(config, rng)
        m = config.m
        gamma_l = np.asarray(robot.fk_left(q[5:5 + m])[0]).ravel()
        gamma_r = np.asarray(robot.fk_right(q[5 + m:])[0]).ravel()
        G_mu = np.r_[_dB(q[2]) @ gamma_l, _dB(q[2]) @ gamma_r][:, None]   # d(B Gamma)/d mu
        C = np.asarray(plat.closed_form_C(q[2], pf))                      # Eq. 8
        K = np.asarray(robot.K(q))
        np.testing.assert_allclose(K[:, 0:2], G_mu @ D + C, atol=1e-13)


def test_paper_printed_D_without_a_is_not_the_kinematics(config, robot):
    pf = config.platform
    q = random_state(config, np.random.default_rng(4))
    m = config.m
    gamma_l = np.asarray(robot.fk_left(q[5:5 + m])[0]).ravel()
    gamma_r = np.asarray(robot.fk_right(q[5 + m:])[0]).ravel()
    G_mu = np.r_[_dB(q[2]) @ gamma_l, _dB(q[2]) @ gamma_r][:, None]
    D_printed = np.array([[-pf.r_w / 2, pf.r_w / 2]])
    C = np.asarray(plat.closed_form_C(q[2], pf))
    # the typo only shows when a != 1, as in the paper's a = 0.5
    assert pf.a != 1.0
    assert np.max(np.abs(np.asarray(robot.K(q))[:, 0:2] - (G_mu @ D_printed + C))) > 1e-3


def test_joint_columns_of_K_are_the_rotated_arm_jacobians(config, robot):
    import casadi as ca

    q = random_state(config, np.random.default_rng(5))
    m = config.m
    th = ca.SX.sym("th", m)
    J = ca.Function("J", [th], [ca.jacobian(robot.fk_left(th)[0], th)])
    c, s = np.cos(q[2]), np.sin(q[2])
    B = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    K = np.asarray(robot.K(q))
    np.testing.assert_allclose(K[0:3, 2:2 + m], B @ np.asarray(J(q[5:5 + m])), atol=1e-13)
    np.testing.assert_allclose(K[0:3, 2 + m:], 0.0, atol=0)   # left hand ignores right joints


def test_C_function_is_the_x_y_rows_of_eq_8(config, robot):
    q = random_state(config, np.random.default_rng(6))
    np.testing.assert_allclose(np.asarray(robot.C(q)), np.asarray(plat.closed_form_C(q[2], config.platform))[0:2],
                               atol=1e-14)


def test_initial_configuration_puts_s_l_at_its_start(config, robot):
    task = config.task("ok-straight")
    q0 = initial_configuration(config, task.initial)
    s_l = np.asarray(robot.s_l(q0)).ravel()
    np.testing.assert_allclose(s_l[:2], [task.initial.x_sl, task.initial.y_sl], atol=1e-15)
    assert s_l[2] == pytest.approx(config.platform.z_m)


def test_second_arm_ur5_gives_a_consistent_model_with_m_from_the_urdf(tmp_path):
    cfg_file = tmp_path / "ur5.toml"
    cfg_file.write_text(
        'name = "ur5"\nextends = "pcvcc:sim.toml"\n'
        '[arms.left]\nurdf = "pcvcc:ur5.urdf"\nframe = "tool0"\n'
        '[arms.right]\nurdf = "pcvcc:ur5.urdf"\nframe = "tool0"\n')
    config = load_config(cfg_file)
    model = build_robot(config.name, config.platform, config.left, config.right)
    assert model.m == 6 and model.K.size_out(0) == (6, 14)
    plant = Plant(config, substeps=8)
    rng = np.random.default_rng(7)
    for _ in range(30):
        q = random_state(config, rng)
        assert np.max(np.abs(np.asarray(model.r(q)).ravel() - plant.measure(q))) < 1e-12


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF convention, written out: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def test_mount_rpy_turns_each_arm_on_the_platform(config, tmp_path):
    """An arm hung upside down and yawed (left) and one pitched (right): r, K and the Python
    plant all place each arm's base frame by R(mount_rpy)."""
    path = tmp_path / "mounted.toml"
    path.write_text('name = "mounted"\nextends = "pcvcc:sim.toml"\n'
                    '[arms.left]\nmount_rpy = [3.141592653589793, 0.0, 0.4]\n'
                    '[arms.right]\nmount_rpy = [0.0, -0.3, 0.0]\n')
    mounted = load_config(path)
    robot = build_robot(mounted.name, mounted.platform, mounted.left, mounted.right)
    plain = build_robot(config.name, config.platform, config.left, config.right)
    plant = Plant(mounted)
    rng = np.random.default_rng(4)
    m = config.m
    rot = (_rpy(np.pi, 0.0, 0.4), _rpy(0.0, -0.3, 0.0))
    for _ in range(20):
        q = random_state(mounted, rng)
        B = np.array([[np.cos(q[2]), -np.sin(q[2]), 0], [np.sin(q[2]), np.cos(q[2]), 0], [0, 0, 1]])
        s = plant.mount_points(q)
        for k, theta in enumerate((q[5:5 + m], q[5 + m:])):
            p = np.asarray((plain.fk_left if k == 0 else plain.fk_right)(theta)[0]).ravel()
            np.testing.assert_allclose(np.asarray(robot.r(q)).ravel()[3 * k:3 * k + 3], B @ (rot[k] @ p) + s[k],
                                       rtol=0, atol=1e-14)
        np.testing.assert_allclose(np.asarray(robot.r(q)).ravel(), plant.measure(q), rtol=0, atol=1e-14)
        omega = rng.uniform(-1, 1, mounted.n_omega)
        assert k_fd_error(mounted, q, omega, Plant(mounted, substeps=8)) < 1e-7


def test_C_turns_with_the_heading(config, robot):
    """C = R(mu) C(mu = 0): what the law's closed-form L (criterion.least_squares_L_turned) assumes."""
    rng = np.random.default_rng(21)
    C0 = np.asarray(robot.C(np.zeros(robot.nq)))
    for _ in range(N_STATES):
        q = random_state(config, rng)
        c, s = np.cos(q[2]), np.sin(q[2])
        np.testing.assert_allclose(np.asarray(robot.C(q)), np.array([[c, -s], [s, c]]) @ C0, rtol=0, atol=1e-15)
