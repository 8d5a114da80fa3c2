"""Quarter turns written the ROS way (1.57079632679, 3.14159265359) leave no ghost constant in
the generated C: the UR5 of example-robot-data, unedited, generates a controller and a plant
with no constant within 1e-9 of 0 or +-1 that is not exactly 0 or +-1."""

from __future__ import annotations

import re

import numpy as np
import pytest

from pcvcc.codegen.generate import generate
from pcvcc.config import load_config
from pcvcc.controller.criterion import HOLD_X_MIN

# C floating literals as CasADi writes them ("1.5707963267948966e+00", "4.8966e-12", "1.")
_FLOAT = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])")


@pytest.fixture(scope="module")
def ur5_c(robots, tmp_path_factory):
    urdf = robots / "ur_description/urdf/ur5_robot.urdf"
    text = urdf.read_text()
    assert "1.57079632679" in text and "3.14159265359" in text   # the file rounds its quarter turns
    folder = tmp_path_factory.mktemp("ur5")
    cfg = folder / "ur5.toml"
    cfg.write_text(f'name = "ur5"\nextends = "pcvcc:sim.toml"\n'
                   f'arms.left = {{ urdf = "{urdf}", base = "base_link", frame = "tool0" }}\n'
                   f'arms.right = {{ urdf = "{urdf}", base = "base_link", frame = "tool0", '
                   f'mount_rpy = [0.0, 0.0, 3.14159265359] }}\n'
                   f'initial = {{ hand_l = [0.4, 0.2, 0.3], hand_r = [-0.4, -0.2, 0.3] }}\n'
                   f'tasks.hexagon.initial = {{ hand_l = [0.3, -0.4, 0.6], hand_r = [-0.3, 0.4, 0.1] }}\n')
    report = generate(load_config(cfg), folder / "generated")
    return report.out_dir


@pytest.mark.parametrize("unit", ["controller", "plant"])
def test_no_constant_is_left_within_1e9_of_0_or_1(ur5_c, unit):
    values = np.array([float(v) for v in _FLOAT.findall((ur5_c / f"ur5_{unit}.c").read_text())])
    assert values.size > 100
    # the criterion's one deliberate tiny constant (the hold factor's floor) is no ghost of a turn
    values = values[values != HOLD_X_MIN]
    for target in (0.0, 1.0, -1.0):
        gap = np.abs(values - target)
        ghosts = values[(gap > 0) & (gap < 1e-9)]
        assert ghosts.size == 0, f"constants within 1e-9 of {target}: {ghosts[:5]}"


def test_without_the_snap_the_same_urdf_would_leave_ghosts(robots, monkeypatch, tmp_path):
    """The control: the UR5's kinematics from its rpy angles as written do carry them."""
    import casadi as ca

    from pcvcc.model import urdf as urdf_module
    from pcvcc.model.arm_kinematics import arm_fk_function

    monkeypatch.setattr(urdf_module, "snapped_rpy", lambda text: text)
    urdf_module._arm_model.cache_clear()
    try:
        f = arm_fk_function(urdf_module.Arm(robots / "ur_description/urdf/ur5_robot.urdf", "tool0", base="base_link"),
                            name="ghosts")
    finally:
        urdf_module._arm_model.cache_clear()   # the other tests get the snapped model back
    gen = ca.CodeGenerator("ghosts.c")
    gen.add(f)
    gen.generate(str(tmp_path) + "/")
    values = np.array([float(v) for v in _FLOAT.findall((tmp_path / "ghosts.c").read_text())])
    gap = np.abs(values)
    assert np.any((gap > 0) & (gap < 1e-9))
