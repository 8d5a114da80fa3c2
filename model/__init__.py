"""Installed as pcvcc.model: the robot, from its arms' URDFs to the symbolic K(theta, mu).

Modules: `urdf` (an arm's URDF read and checked), `cpp_helper` and `arm_kinematics` (an arm's
symbolic forward kinematics by Pinocchio), `hand_kinematics` (the hand point and its Jacobian in
the world, written out for the step), `platform` (the differential-drive platform, Eqs.
1-8), `robot` (both arms on the platform: r, K, N, Eqs. 10-11). This layer knows nothing of
configs or tasks: the config layer above reads the TOML and calls it.
"""

from pathlib import Path

URDF_DIR = Path(__file__).resolve().parent / "urdf"  # the URDFs shipped with pcvcc ("pcvcc:NAME.urdf")
