"""Tests of pcvcc.model.arm_kinematics: Pinocchio-derived symbolic FK against numeric Pinocchio.

The C++ helper is built at most once per cache directory (the default user cache unless
PCVCC_CACHE_DIR is set), so only the first run on a machine pays the ~1 min compile.
"""

from __future__ import annotations

import os
from pathlib import Path

import casadi
import numpy as np
import pinocchio as pin
import pytest

from pcvcc.errors import BuildError
from pcvcc.model import URDF_DIR, cpp_helper
from pcvcc.model.urdf import Arm, ArmInfo, arm_model, frame_index, inspect_arm
from pcvcc.model import arm_kinematics as ak
from pcvcc import locations

SAWYER = URDF_DIR / "sawyer6.urdf"
UR5 = URDF_DIR / "ur5.urdf"
ARMS = {"sawyer6": Arm(SAWYER, "hand"), "ur5": Arm(UR5, "tool0")}
N_SAMPLES = 200

# UR5 standard DH figures, as published by Universal Robots.
UR5_D = np.array([0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823])
UR5_A = np.array([0.0, -0.425, -0.39225, 0.0, 0.0, 0.0])
UR5_ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])

@pytest.fixture(scope="session")
def fk_functions() -> dict[str, casadi.Function]:
    return {name: ak.arm_fk_function(arm) for name, arm in ARMS.items()}


def _random_configs(info: ArmInfo, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(info.lower), info.lower, -np.pi)   # a continuous joint: one turn
    hi = np.where(np.isfinite(info.upper), info.upper, np.pi)
    return rng.uniform(lo, hi, size=(N_SAMPLES, info.nq))


def _dh_position(theta: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    for th, d, a, al in zip(theta, UR5_D, UR5_A, UR5_ALPHA):
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        T = T @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])
    return T[:3, 3]


def test_route_is_cpp_helper_on_pip_install_without_pinocchio_casadi():
    try:
        import pinocchio.casadi  # noqa: F401
    except ImportError:
        assert ak.route() == "cpp-helper"
    else:
        assert ak.route() == "pinocchio.casadi"


@pytest.mark.parametrize("arm", ARMS)
def test_fk_function_is_sx_with_named_theta_p_R_J(fk_functions, arm):
    f = fk_functions[arm]
    nq = inspect_arm(ARMS[arm]).nq
    assert f.is_a("SXFunction")
    assert f.name() == "arm_fk"
    assert f.name_in() == ["theta"] and f.name_out() == ["p", "R", "J"]
    assert f.size_in("theta") == (nq, 1)
    assert f.size_out("p") == (3, 1) and f.size_out("R") == (3, 3) and f.size_out("J") == (3, nq)
    assert all(f.sparsity_out(i).is_dense() for i in range(2))
    # Calling with SX symbols inlines the expressions instead of embedding a call node.
    q = casadi.SX.sym("q", nq)
    p, R, _ = f(q)
    assert isinstance(p, casadi.SX) and isinstance(R, casadi.SX)
    assert casadi.depends_on(p, q) and casadi.depends_on(R, q)


@pytest.mark.parametrize("arm", ARMS)
def test_p_R_and_jacobian_match_numeric_pinocchio_at_random_configs(fk_functions, arm):
    urdf, frame = ARMS[arm].urdf, ARMS[arm].frame
    info = inspect_arm(ARMS[arm])
    theta = casadi.SX.sym("theta", info.nq)
    p_sym, R_sym, J_sym = fk_functions[arm](theta)
    check = casadi.Function("check", [theta], [p_sym, R_sym, J_sym, casadi.jacobian(p_sym, theta)])

    # Pinocchio's own model of the unedited URDF (these two have no joint off the chain)
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    fid = frame_index(model, frame, "", urdf)
    for q in _random_configs(info, seed=sum(map(ord, arm))):
        p, R, J, J_ad = (np.array(v) for v in check(q))
        pin.framesForwardKinematics(model, data, q)
        J_ref = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(p.ravel(), data.oMf[fid].translation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(R, data.oMf[fid].rotation, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J_ad, J_ref, rtol=0, atol=1e-12)   # J is dp/dtheta


def test_sawyer_check_point_position(fk_functions):
    p = np.array(fk_functions["sawyer6"](theta=[0, -0.67, 0, 1.3, 0, 0.5])["p"]).ravel()
    np.testing.assert_allclose(p, [0.775, 0.160, 0.208], rtol=0, atol=1e-3)


def test_ur5_urdf_equals_standard_dh_forward_kinematics_at_random_angles(fk_functions):
    info = inspect_arm(ARMS["ur5"])
    assert info.nq == 6
    for q in _random_configs(info, seed=5):
        p = np.array(fk_functions["ur5"](theta=q)["p"]).ravel()
        np.testing.assert_allclose(p, _dh_position(q), rtol=0, atol=1e-9)


@pytest.mark.skipif(ak.route() != "cpp-helper", reason="cache exists only on the cpp-helper route")
def test_second_call_reuses_cached_binary_and_function(fk_functions):
    binary = cpp_helper._helper_binary()
    chain = arm_model(ARMS["sawyer6"])
    saved = cpp_helper.saved_function(chain.binary(), chain.frame_id, "arm_fk", "sawyer6")
    stamps = (binary.stat().st_mtime_ns, saved.stat().st_mtime_ns)
    f = ak.arm_fk_function(ARMS["sawyer6"])
    assert cpp_helper._helper_binary() == binary
    assert (binary.stat().st_mtime_ns, saved.stat().st_mtime_ns) == stamps
    assert f.is_a("SXFunction")


@pytest.mark.skipif(ak.route() != "cpp-helper", reason="cache exists only on the cpp-helper route")
def test_changed_urdf_bytes_give_a_new_saved_function(fk_functions, tmp_path):
    binary_stamp = cpp_helper._helper_binary().stat().st_mtime_ns
    chain = arm_model(ARMS["sawyer6"])
    original = cpp_helper.saved_function(chain.binary(), chain.frame_id, "arm_fk", "sawyer6")
    # Lengthen the hand by 0.1 m: a new model must give a new Function, not the cached one.
    changed = tmp_path / "sawyer_long.urdf"
    changed.write_text(SAWYER.read_text().replace('xyz="0 0 0.0245"', 'xyz="0 0 0.1245"'))
    assert changed.read_text() != SAWYER.read_text()
    long_chain = arm_model(Arm(changed, "hand"))
    new = cpp_helper.saved_function(long_chain.binary(), long_chain.frame_id, "arm_fk", "long")
    assert new != original and new.is_file() and original.is_file()
    assert cpp_helper._helper_binary().stat().st_mtime_ns == binary_stamp
    q = [0, -0.67, 0, 1.3, 0, 0.5]
    p_old = np.array(ak.arm_fk_function(ARMS["sawyer6"])(theta=q)["p"]).ravel()
    p_new = np.array(ak.arm_fk_function(Arm(changed, "hand"))(theta=q)["p"]).ravel()
    assert np.linalg.norm(p_new - p_old) == pytest.approx(0.1, abs=1e-9)


@pytest.mark.skipif(ak.route() != "cpp-helper", reason="compiler is used only on the cpp-helper route")
def test_missing_compiler_raises_build_error_saying_install_gxx(tmp_path, monkeypatch):
    monkeypatch.setenv("PCVCC_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("CXX", str(tmp_path / "no-such-g++"))
    with pytest.raises(BuildError, match="install g\\+\\+"):
        ak.arm_fk_function(ARMS["sawyer6"])


@pytest.mark.skipif(ak.route() != "cpp-helper", reason="headers are used only on the cpp-helper route")
def test_missing_pinocchio_casadi_header_raises_build_error_naming_package(tmp_path, monkeypatch):
    real = cpp_helper._toolchain()
    # Keep only casadi's include dirs, as if libpinocchio's headers were not installed.
    kept = tuple(d for d in real.include_dirs if "casadi" in d.parts)
    fake = cpp_helper._Toolchain(real.cxx, kept, real.lib_dirs, real.defines)
    monkeypatch.setenv("PCVCC_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(cpp_helper, "_toolchain", lambda: fake)
    with pytest.raises(BuildError, match="pinocchio/autodiff/casadi.hpp.*pip install pin"):
        ak.arm_fk_function(ARMS["sawyer6"])


def test_cache_dir_follows_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("PCVCC_CACHE_DIR", str(tmp_path / "a"))
    assert locations.cache_dir() == (tmp_path / "a").resolve()
    monkeypatch.delenv("PCVCC_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert locations.cache_dir() == (tmp_path / "xdg" / "pcvcc").resolve()
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert locations.cache_dir() == (Path(os.path.expanduser("~")) / ".cache" / "pcvcc").resolve()
