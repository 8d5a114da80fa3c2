"""The differential-drive platform, symbolic (Section 2, Eqs. 1-8).

The platform frame has its origin at the axle midpoint s_p, X_s forward and the left wheel on
+Y_s. Its configuration is (x_sp, y_sp, mu) in the world and the wheel angles (phi_l, phi_r).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from pcvcc.model.urdf import snapped, snapped_angle


@dataclass(frozen=True)
class Platform:
    """Differential-drive platform geometry (Table 1, Fig. 2) [m]: the config's [platform] table.

    Each field's metadata is what the config's reader (pcvcc.config.fields.read_fields) checks:
    its unit, its check ("positive") and what it is. Plain dicts, since this layer knows no config.
    """

    a: float = field(metadata=dict(unit="m", check="positive", doc="half axle length, s_p to each drive wheel"))
    r_w: float = field(metadata=dict(unit="m", check="positive", doc="drive-wheel radius"))
    x_l: float = field(metadata=dict(unit="m", doc="left arm mount s_l = (x_l, +y_l, z_m) in the platform frame"))
    y_l: float = field(metadata=dict(unit="m", doc="see x_l"))
    x_r: float = field(metadata=dict(unit="m", doc="right arm mount s_r = (x_r, -y_r, z_m)"))
    y_r: float = field(metadata=dict(unit="m", doc="see x_r"))
    z_m: float = field(metadata=dict(unit="m", doc="mount height above the axle plane (not given by the paper)"))


def rotation(mu: ca.SX) -> ca.SX:
    """B(mu) of Eq. 6: platform frame to world frame."""
    c, s = ca.cos(mu), ca.sin(mu)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def mount_offsets(platform: Platform) -> tuple[ca.DM, ca.DM]:
    """Arm mount points in the platform frame: s_l = (x_l, +y_l, z_m), s_r = (x_r, -y_r, z_m),
    the two front corners (the reading under which Eq. 5 is the derivative of the mount position)."""
    return (ca.DM([platform.x_l, platform.y_l, platform.z_m]),
            ca.DM([platform.x_r, -platform.y_r, platform.z_m]))


def mount_rotation(rpy: tuple[float, float, float]) -> np.ndarray:
    """An arm base frame's orientation in the platform frame (3 x 3), from URDF roll-pitch-yaw
    [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)), snapped like the URDF's placements so that a
    quarter-turn mount gives exact 0 and +-1 entries."""
    return snapped(pin.rpy.rpyToMatrix(*(snapped_angle(float(a)) for a in rpy)))


def base_rates(platform: Platform) -> ca.DM:
    """Forward speed and turn rate from the wheel rates, [v; mu'] = D2 [phi_l'; phi_r'] (Eqs. 1, 3,
    with the notes' fix: mu' uses r_w / (2a))."""
    k = platform.r_w / 2.0
    return ca.DM([[k, k], [-k / platform.a, k / platform.a]])


def closed_form_C(mu: ca.SX, platform: Platform) -> ca.SX:
    """C of Eq. 8 (6x2): world velocities of s_l and s_r per wheel rate, as the paper prints it."""
    rw, a = platform.r_w, platform.a
    c, s = ca.cos(mu), ca.sin(mu)
    h, g = rw / 2.0, rw / (2.0 * a)
    xl, yl, xr, yr = platform.x_l, platform.y_l, platform.x_r, platform.y_r
    rows = [
        [(h + g * yl) * c + g * s * xl, (h - g * yl) * c - g * s * xl],
        [(h + g * yl) * s - g * c * xl, (h - g * yl) * s + g * c * xl],
        [0, 0],
        [(h - g * yr) * c + g * s * xr, (h + g * yr) * c - g * s * xr],
        [(h - g * yr) * s - g * c * xr, (h + g * yr) * s + g * c * xr],
        [0, 0],
    ]
    return ca.vertcat(*[ca.horzcat(*row) for row in rows])
