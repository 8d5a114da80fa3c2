"""The servo model's monitors (pcvcc.controller.monitor_design): a servo lag the law is not told,
or told too short, stops the run with the mismatch fault before the robot is a millimetre off
(`pcvcc run` exits 3); the thresholds scale with the sensors; the innovation monitor's step
allowance is there only for a told lag, and a reading stuck 5 cm off is still caught with it."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task
from pcvcc.cli import main
from pcvcc.config import load_config
from pcvcc.errors import ConfigError
from pcvcc.controller.faults import FAULT_INNOVATION, FAULT_MISMATCH, MONITOR_FAULTS, STOPPING_FAULTS
from pcvcc.controller.kalman import estimator_design
from pcvcc.controller.monitor_design import BOUND_CAP, monitor_values
from pcvcc.controller.ports import step_call
from pcvcc.tasks.log import RunLog
from pcvcc.tasks.world import World

ENCODER_16 = 9.587379924285257e-05   # 2 pi / 2^16 [rad]
WRONG = f'''extends = "pcvcc:sim.toml"

[plants.untold]
description = "10 ms servo lag, 16-bit encoders; the law told no lag"
lag_s = 0.01
encoder_rad = {ENCODER_16!r}
controller = {{ encoder_rad = {ENCODER_16!r} }}

[plants.told-5ms]
description = "10 ms servo lag, 16-bit encoders; the law told 5 ms"
lag_s = 0.01
encoder_rad = {ENCODER_16!r}
controller = {{ lag_s = 0.005, encoder_rad = {ENCODER_16!r} }}
'''


def test_mismatch_is_a_latched_stopping_fault():
    assert FAULT_MISMATCH & STOPPING_FAULTS and FAULT_MISMATCH & MONITOR_FAULTS


@pytest.mark.parametrize("plant", ["untold", "told-5ms"])
def test_a_lag_the_law_is_not_told_or_told_short_is_stopped_by_the_mismatch_fault(plant, tmp_path, capsys):
    # before the monitor, both ran to their end with no fault, 3.0e-3 m and 1.48e-3 m off (true state)
    source = tmp_path / "wrong.toml"
    source.write_text(WRONG)
    out = tmp_path / "out"
    code = main(["run", "ok-straight", "--backend", "python", "--plant", plant, "--config", str(source), "--json",
                 "--no-plots", "--out", str(out)])
    figures = json.loads(capsys.readouterr().out)
    assert code == 3
    assert figures["final_fault"] & FAULT_MISMATCH and not figures["fault_bits"] & FAULT_INNOVATION
    (path,) = out.glob(f"*/ok-straight-pcvcc-python-{plant}/log.npz")   # (the folder is the config's name)
    log = RunLog.read(path)
    flagged = np.flatnonzero(log.col("fault").astype(int) & FAULT_MISMATCH)
    # stopped before the robot was a millimetre (run.max_err) off its path, and it stayed stopped
    first = flagged[0]
    assert log.col("track_err")[:first + 1].max() < figures["max_err_allowed"]
    assert np.array_equal(flagged, np.arange(first, len(log.data)))


def _settings(config, **told):
    return dataclasses.replace(config.controller, **told)


def _values(config, settings):
    return monitor_values(config, settings, estimator_design(config, settings))


def test_the_mismatch_bound_scales_with_the_sensors_and_a_fully_trusted_reading_is_never_flagged(config):
    mo = config.monitors
    exact = _values(config, config.controller)
    assert np.all(exact["mis_bound"] == BOUND_CAP) and exact["mis_guard"] == pytest.approx(config.period)
    bounds = []
    for bits in (12, 14, 16, 18, 20):
        res = 2 * np.pi / 2 ** bits
        v = _values(config, _settings(config, lag_s=(0.01,), encoder_rad=res))
        # at least mismatch_sigmas times the reading's own spread (the filter's spread is no less)
        assert np.all(v["mis_bound"] >= mo.mismatch_sigmas * res / np.sqrt(12))
        bounds.append(v["mis_bound"])
    assert np.all(np.diff(np.array(bounds), axis=0) < 0)   # finer encoders, a tighter bound


def test_the_step_allowance_is_there_only_for_a_told_lag_and_the_pose_moves_with_the_wheels(config):
    none = _values(config, config.controller)
    assert none["step_decay_wheels"] == none["step_decay_joints"] == 0 and not np.any(none["step_scale"])
    told = _values(config, _settings(config, lag_s=(0.012, 0.012) + (0.001,) * (config.n_omega - 2)))
    slow = config.monitors.step_lag_factor * 0.012
    assert told["step_decay_wheels"] == pytest.approx(np.exp(-config.period / slow))
    pf, scale = config.platform, told["step_scale"]
    assert scale[0] == scale[1] == pytest.approx(pf.r_w * scale[3]) and scale[2] == pytest.approx(pf.r_w / pf.a * scale[3])
    assert 0 < scale[5] < scale[3] < config.period


def test_a_reading_stuck_5_cm_off_is_still_caught_by_the_innovation_monitor_on_lagging_servos(config):
    # the plant's servos lag 10 ms and the law is told: the step allowance is on; from t = 1 s the
    # pose reads 5 cm off and stays there
    setup = setup_task(config, "ok-straight", plant="lag10-encoders16")
    world = World(setup.config, setup.plant, setup.q0)
    s, mem, stuck = np.zeros(6), setup.initial_memory(), None
    faults = []
    for k in range(1200):
        t = k * setup.h
        q_meas, seq = world.read()[:2]
        if k == 1000:
            stuck = q_meas + np.r_[0.05, np.zeros(config.nq - 1)]
        r_p, dr_p, ddr_p = (np.asarray(v).ravel() for v in setup.path(t))
        out = step_call(setup.step, t=t, q=q_meas if stuck is None else stuck, seq=seq, r_p=r_p, dr_p=dr_p,
                        ddr_p=ddr_p, p=setup.params, s=s, mem=mem)
        s, mem = out["s_next"], out["mem_next"]
        faults.append(int(out["fault"][0]))
        world.advance(np.asarray(out["omega"]).ravel(), setup.h)
    faults = np.array(faults)
    assert not np.any(faults[:1000])
    assert np.all(faults[1050:] & FAULT_INNOVATION)


def test_a_run_of_the_told_servos_is_not_flagged(config):
    # the same servos and encoders, the law told both (the shipped plant): no fault over 3 s
    setup = setup_task(config, "ok-straight", plant="lag10-encoders16")
    log = run_python(setup, steps=3000)
    assert not np.any(log.col("fault")) and log.col("track_err").max() < 7e-5


def test_a_step_lag_factor_below_one_is_refused_naming_it(tmp_path):
    source = tmp_path / "c.toml"
    source.write_text('extends = "pcvcc:sim.toml"\n[monitors]\nmismatch_sigmas = 3.0\nstep_lag_factor = 0.5\n')
    with pytest.raises(ConfigError) as refused:
        load_config(source)
    assert "monitors.step_lag_factor: must be >= 1" in str(refused.value)
    source.write_text('extends = "pcvcc:sim.toml"\n[monitors]\nmismatch_sigmas = 3.0\nstep_lag_factor = 4.0\n')
    assert load_config(source).monitors.mismatch_sigmas == 3.0
