"""Symbolic forward kinematics of one arm, derived by Pinocchio from a URDF.

The controller needs the end-effector position p(theta) and rotation R(theta) as CasADi SX
expressions so that it can differentiate and code-generate them. Pinocchio computes them on a
model cast to ``casadi::SX``. Two routes lead there:

* ``pinocchio.casadi`` (conda-forge, robotpkg and source builds): used directly.
* ``cpp-helper``: the pip wheels lack ``pinocchio.casadi``; a small C++ program against the
  headers they do ship writes the same Function (pcvcc.model.cpp_helper).

Angles are in rad, lengths in m, velocities in rad/s.
"""

from __future__ import annotations

import functools
import re

import casadi

from pcvcc.errors import BuildError, ConfigError
from pcvcc.model import cpp_helper
from pcvcc.model.urdf import Arm, ArmModel, arm_model


def route() -> str:
    """Which way this machine builds the symbolic kinematics.

    Returns:
        ``"pinocchio.casadi"`` if Pinocchio's CasADi Python module imports, else ``"cpp-helper"``.
    """
    return "pinocchio.casadi" if _cpin() is not None else "cpp-helper"


def arm_fk_function(arm: Arm, name: str = "arm_fk") -> casadi.Function:
    """Build the SX Function ``name(theta) -> (p, R, J)`` of the arm's frame, derived by Pinocchio.

    Both routes start from the same chain model (pcvcc.model.urdf.arm_model: joints off the
    chain locked, continuous joints revolute, placements relative to the base link and snapped).

    Args:
        arm: the arm (URDF, base link, frame, locked joints).
        name: the Function's name; a C identifier, since it ends up in generated code.

    Returns:
        An SX Function with input ``theta`` (m x 1, [rad]) and outputs ``p`` (3 x 1, [m], frame
        origin in the arm's base frame), ``R`` (3 x 3, frame orientation in the base frame) and
        ``J`` (3 x m, dp/dtheta from Pinocchio's geometric frame Jacobian, far fewer operations
        than differentiating ``p``). Calling it with SX arguments inlines the expressions.

    Raises:
        ModelError: the URDF, base or frame is unusable (see :func:`arm_model`).
        ConfigError: ``name`` is not a C identifier.
        BuildError: the C++ helper cannot be built or fails (``cpp-helper`` route only).
    """
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
        raise ConfigError(f"Function name {name!r} is not a C identifier", value=name)
    chain = arm_model(arm)
    cpin = _cpin()
    if cpin is not None:
        return _fk_with_pinocchio_casadi(cpin, chain, name)
    what = f"{arm.urdf} (frame '{arm.frame}')"
    f = casadi.Function.load(str(cpp_helper.saved_function(chain.binary(), chain.frame_id, name, what)))
    m = chain.info.nq
    if not f.is_a("SXFunction") or f.size1_in(0) != m or f.name_out() != ["p", "R", "J"]:
        raise BuildError(f"the helper's Function for {what} is not an SX Function of {m} angles")
    return f


# --- route 1: pinocchio.casadi ----------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _cpin():
    """The ``pinocchio.casadi`` module, or None where this Pinocchio build lacks it."""
    try:
        import pinocchio.casadi as cpin  # noqa: PLC0415 - optional, absent from pip wheels
    except ImportError:
        return None
    return cpin


def _fk_with_pinocchio_casadi(cpin, chain: ArmModel, name: str) -> casadi.Function:
    cmodel = cpin.Model(chain.model)
    cdata = cmodel.createData()
    theta = casadi.SX.sym("theta", chain.model.nq)
    cpin.computeJointJacobians(cmodel, cdata, theta)
    cpin.updateFramePlacements(cmodel, cdata)
    placement = cdata.oMf[chain.frame_id]
    p = casadi.SX(placement.translation)
    R = casadi.SX(placement.rotation)
    J = casadi.SX(cpin.getFrameJacobian(cmodel, cdata, chain.frame_id, cpin.LOCAL_WORLD_ALIGNED))[0:3, :]
    return casadi.Function(name, [theta], [p, R, J], ["theta"], ["p", "R", "J"])
