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
from pathlib import Path

import casadi
import numpy as np
import pinocchio as pin

from pcvcc.errors import BuildError, ConfigError
from pcvcc.model import cpp_helper
from pcvcc.model.urdf import checked_model


def route() -> str:
    """Which way this machine builds the symbolic kinematics.

    Returns:
        ``"pinocchio.casadi"`` if Pinocchio's CasADi Python module imports, else ``"cpp-helper"``.
    """
    return "pinocchio.casadi" if _cpin() is not None else "cpp-helper"


def arm_fk_function(urdf: Path, frame: str, name: str = "arm_fk") -> casadi.Function:
    """Build the SX Function ``name(theta) -> (p, R)`` of one frame, derived by Pinocchio.

    Args:
        urdf: path to the URDF file (fixed base: the URDF root link is the arm base frame).
        frame: the frame whose placement is computed.
        name: the Function's name; a C identifier, since it ends up in generated code.

    Returns:
        An SX Function with input ``theta`` (nq x 1, [rad]) and outputs ``p`` (3 x 1, [m], frame
        origin in the URDF root frame), ``R`` (3 x 3, frame orientation in the root frame) and
        ``J`` (3 x nq, dp/dtheta from Pinocchio's geometric frame Jacobian, far fewer operations
        than differentiating ``p``). Calling it with SX arguments inlines the expressions.

    Raises:
        ModelError: the URDF or frame is unusable (see :func:`inspect_arm`).
        ConfigError: ``name`` is not a C identifier.
        BuildError: the C++ helper cannot be built or fails (``cpp-helper`` route only).
    """
    urdf = Path(urdf).resolve()
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
        raise ConfigError(f"Function name {name!r} is not a C identifier", value=name)
    model, frame_id, info = checked_model(urdf, frame)
    cpin = _cpin()
    if cpin is not None:
        return _fk_with_pinocchio_casadi(cpin, model, frame_id, name)
    f = casadi.Function.load(str(cpp_helper.saved_function(urdf, frame, name)))
    if not f.is_a("SXFunction") or f.size1_in(0) != info.nq or f.name_out() != ["p", "R", "J"]:
        raise BuildError(f"the helper's Function for {urdf} is not an SX Function of {info.nq} angles")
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


def _snapped_placement(M: pin.SE3) -> pin.SE3:
    """The C++ helper's snap: entries within 1e-15 of 0 or +-1 become exact (cos(pi/2) = 6e-17
    would otherwise be a live operand in every product of the symbolic kinematics)."""
    def snap(a: np.ndarray) -> np.ndarray:
        out = a.copy()
        for v in (0.0, 1.0, -1.0):
            out[np.abs(out - v) < 1e-15] = v
        return out

    return pin.SE3(snap(M.rotation), snap(M.translation))


def _fk_with_pinocchio_casadi(cpin, model: pin.Model, frame_id: int, name: str) -> casadi.Function:
    model = model.copy()
    for i in range(len(model.jointPlacements)):
        model.jointPlacements[i] = _snapped_placement(model.jointPlacements[i])
    for i in range(len(model.frames)):
        frame = model.frames[i]
        frame.placement = _snapped_placement(frame.placement)
        model.frames[i] = frame
    cmodel = cpin.Model(model)
    cdata = cmodel.createData()
    theta = casadi.SX.sym("theta", model.nq)
    cpin.computeJointJacobians(cmodel, cdata, theta)
    cpin.updateFramePlacements(cmodel, cdata)
    placement = cdata.oMf[frame_id]
    p = casadi.SX(placement.translation)
    R = casadi.SX(placement.rotation)
    J = casadi.SX(cpin.getFrameJacobian(cmodel, cdata, frame_id, cpin.LOCAL_WORLD_ALIGNED))[0:3, :]
    return casadi.Function(name, [theta], [p, R, J], ["theta"], ["p", "R", "J"])


