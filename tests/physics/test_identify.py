"""Knowing the servos: the step-response fit recovers the time constant and droop set on a test
servo; on the robot it finds every channel, and the shipped config tells the law what it finds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pcvcc.cli import main
from pcvcc.physics.servo_fit import fit_first_order, identify_servos, step_response
from pcvcc.runs.identify import lag_text, with_lag
from pcvcc.tasks.robots import initial_configuration

TEST_SERVO = """
<mujoco>
  <option timestep="1e-5" integrator="implicitfast" gravity="0 0 0"/>
  <worldbody>
    <body>
      <joint name="j" type="hinge" axis="0 0 1" armature="{armature}"/>
      <inertial pos="0 0 0" mass="1" diaginertia="{izz} {izz} {izz}"/>
    </body>
  </worldbody>
  <actuator><velocity joint="j" kv="{kv}"/></actuator>
</mujoco>
"""


@pytest.mark.parametrize("izz, armature, kv, load", [(0.02, 0.03, 10.0, 0.0), (0.5, 0.0, 100.0, 2.0)])
def test_the_fit_recovers_the_time_constant_and_droop_set_on_a_test_servo(izz, armature, kv, load):
    model = mujoco.MjModel.from_xml_string(TEST_SERVO.format(izz=izz, armature=armature, kv=kv))
    data = mujoco.MjData(model)
    data.qfrc_applied[0] = -load             # a steady load: the servo gives up load / kv
    tau, droop = (izz + armature) / kv, load / kv
    t, v, v0 = step_response(model, data, np.array([0]), np.array([0]), np.array([0.5]), hold_s=20 * tau,
                             response_s=10 * tau)
    assert v0[0] == pytest.approx(-droop, rel=1e-3)   # the sag at a zero command
    fit = fit_first_order(t, v[:, 0], v0[0], 0.5, "test")
    assert fit.tau == pytest.approx(tau, rel=2e-3) and fit.droop == pytest.approx(droop, rel=2e-3, abs=1e-6)
    assert fit.rms < 1e-3 * 0.5


def test_the_robots_servos_are_all_identified_and_the_shipped_config_tells_the_law_their_lags(config):
    ident = identify_servos(config, config.plant("mujoco"), initial_configuration(config, config.task("ok-straight").initial))
    assert len(ident.fits) == 2 + 2 * config.m and all(f.tau > 0 for f in ident.fits)
    # the wheels drive the platform's whole mass: much slower than the joints
    assert ident.wheels_s > 5 * max(f.tau for f in ident.fits[1:-1])
    # the shoulder holds the arm's weight: it sags with a zero command
    shoulder = next(f for f in ident.fits if f.channel == "l_j1")
    assert abs(shoulder.v_start) > 1e-3 and shoulder.droop == pytest.approx(-shoulder.v_start, abs=1e-3)
    told = config.plant("mujoco").controller.lag_s
    assert lag_text(told[0], told[2]) == lag_text(ident.wheels_s, ident.joints_s)
    assert not any(config.plant("mujoco-untold").controller.lag_s)


def test_identify_check_passes_on_the_shipped_config_and_refuses_a_kinematic_plant(tmp_path, capsys):
    assert main(["identify", "--check", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "sim" / "mujoco" / "servos.png").is_file()
    assert main(["identify", "--plant", "lag5", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "plant 'lag5' is a kinematic plant" in err and "Traceback" not in err


def test_the_lag_is_written_into_the_plants_controller_table_keeping_its_other_keys():
    text = '[plants.p]\nkind = "mujoco"\n\n[plants.p.controller]\ngain_pose = 1.0\nlag_s = 0.0\n\n[plants.q]\nslip = 0.1\n'
    out = with_lag(text, "p", 0.0125, 0.0009)
    assert "lag_s = { wheels = 0.0125, joints = 0.0009 }" in out and "gain_pose = 1.0" in out
    assert out.count("lag_s") == 1 and out.index("lag_s") < out.index("[plants.q]")
    assert with_lag(out, "p", 0.0125, 0.0009) == out          # idempotent
    added = with_lag('[plants.p]\nkind = "mujoco"\n', "p", 0.01, 0.001)
    assert added.endswith("[plants.p.controller]\n# written by `pcvcc identify` (step responses of the servos; "
                          "docs/physics.md, \"Knowing the servos\")\nlag_s = { wheels = 0.01, joints = 0.001 }\n")
    # a file an older version wrote, whose mark cited the README, gets one mark, the current one
    assert with_lag(added.replace("docs/physics.md", "README"), "p", 0.01, 0.001) == added
