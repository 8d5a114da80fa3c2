"""The controller on a real robot's plant (issue 11's table): every shipped plant on ok-straight in
the C harness meets its bound, Python agrees, the unguarded delay is flagged and fails the run."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json

import numpy as np
import pytest

from pcvcc.backends import c as c_backend
from pcvcc.backends.c import run_c
from pcvcc.backends.setup import setup_task
from pcvcc.cli import EXIT_OFF_PATH, EXIT_STOPPED, main
from pcvcc.codegen import build as build_module
from pcvcc.controller.faults import FAULT_MISMATCH, FAULT_OSCILLATION
from pcvcc.runs.metrics import PAPER_PCVCC, TABLE2_KEYS, run_metrics
from pcvcc.runs import robustness
from pcvcc.runs.robustness import KEYS, run_robustness

# plant: (max_track_err, chatter_rms, bound_share, max_abs_omega) bounds, None where none is asked
MUST = {
    "ideal": (1.5e-6, None, None, None),
    "delay1": (2e-6, None, None, None),
    "delay2": (2e-6, None, None, None),
    "lag5": (2e-6, None, None, None),
    "delay1-lag5": (2e-6, None, None, None),
    "encoders": (7e-5, 0.01, None, None),
    "base-noise": (1e-3, 0.05, None, 0.6),
    "delay1-lag5-noise": (2e-4, 0.05, 0.01, None),
    "delay2-as-1": (1e-3, None, 0.01, None),
    # issue 20: a reading 1 or 2 periods old at random, its age told; periods of (1 +- 0.1) h
    "age1-2-known": (2e-6, None, None, None),
    "jitter": (2e-5, None, None, None),
    # issue 20: a platform that slips 30 % under a 1e-4 localiser, both told: tracked within 1 mm
    "slip-localiser": (1e-3, 0.05, None, None),
    # issue 26: a lagging servo on noisy sensors, told both (stopped, fault 96, before the feedback's design)
    "lag10-encoders16": (7e-5, 0.01, None, None),
    "lag5-localiser": (3.9e-4, 0.01, None, None),
}


@pytest.fixture(scope="module")
def c_rows(c_model, tmp_path_factory):
    """`pcvcc robustness --backend c --json`, on the session's generated and built model."""
    mp = pytest.MonkeyPatch()
    mp.setattr(c_backend, "default_generated_root", lambda cfg: c_model.generated_root)
    mp.setattr(build_module, "default_build_dir", lambda name: c_model.build_root / name)
    out = tmp_path_factory.mktemp("robustness")
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main(["robustness", "--backend", "c", "--json", "--jobs", "2", "--out", str(out)]) == 0
    mp.undo()
    obj = json.loads(buffer.getvalue())
    assert json.loads((out / "robustness.json").read_text()) == obj and (out / "robustness.png").is_file()
    return {row["name"]: row for row in obj["scenarios"]}


def test_the_json_has_every_kinematic_plant_with_the_required_keys(config, c_rows):
    # the C harness's world is the kinematic one: MuJoCo plants run in Python only
    assert list(c_rows) == [name for name, plant in config.plants.items() if plant.kind == "kinematic"]
    assert "mujoco" in config.plants and "mujoco" not in c_rows
    for row in c_rows.values():
        assert set(KEYS) | {"name", "description", "expect", "max_err_allowed", "failed"} == set(row)
        assert row["failed"] is None, row   # every shipped row does what it should (the sweep exits 0)


@pytest.mark.parametrize("plant", sorted(MUST))
def test_each_plant_meets_its_bound_in_the_c_harness_with_no_fault(c_rows, plant):
    row = c_rows[plant]
    track, chatter, bound, omega = MUST[plant]
    assert row["max_track_err"] <= track, row
    assert chatter is None or row["chatter_rms"] <= chatter, row
    assert bound is None or row["bound_share"] <= bound, row
    assert omega is None or row["max_abs_omega"] <= omega, row
    assert row["fault_bits"] == 0 and not any(row["fault_periods"].values()), row


def test_the_ideal_plant_still_beats_every_table_2_figure(config, c_model):
    log = run_c(setup_task(config, "ok-straight"), generated_root=c_model.generated_root,
                build_root=c_model.build_root)
    figures = run_metrics(log, config.task("ok-straight"))
    for key in TABLE2_KEYS:
        assert figures[key] < PAPER_PCVCC[key], key


def test_readings_missing_for_3_to_10_periods_every_33_stop_nothing_for_oscillation(c_rows):
    row = c_rows["dropout"]
    # the longest dropouts are stale stops (faults.stale_periods = 10), not latched: the command
    # ramps back, and nothing counts as an oscillation
    assert row["fault_periods"]["oscillation"] == 0 and not row["fault_bits"] & FAULT_OSCILLATION, row
    assert row["max_track_err"] <= 1e-3, row


def test_slip_under_odometry_is_not_seen_and_not_flagged(c_rows):
    row = c_rows["slip-odometry"]
    # no controller can see it: the wheels say the platform went where it was sent
    assert row["max_track_err"] > 5e-4 and row["fault_bits"] == 0


@pytest.mark.parametrize("plant", ["fast5-told10", "fast0-told10"])
def test_a_servo_faster_than_told_is_stopped_by_the_mismatch_fault_before_it_is_a_millimetre_off(config, c_model,
                                                                                                 plant):
    # issue 26: the law told 10 ms, the servo lags 5 ms or not at all (16-bit encoders, told): the
    # mismatch monitor stops it (it would otherwise follow its model, not the robot)
    setup = setup_task(config, "ok-straight", plant=plant)
    log = run_c(setup, generated_root=c_model.generated_root, build_root=c_model.build_root)
    fault = log.col("fault").astype(int)
    first = int(np.argmax(fault != 0))
    assert fault[first] == FAULT_MISMATCH and np.all(fault[first:] & FAULT_MISMATCH)   # the first bit, latched
    assert log.col("track_err")[:first].max() < 1e-3   # flagged before it is a millimetre off


def test_the_unguarded_delay_is_flagged_within_0_1_s_of_its_cycle_and_fails_the_run(config, c_model, tmp_path,
                                                                                      monkeypatch, capsys):
    setup = setup_task(config, "ok-straight", plant="delay2-uncompensated")
    log = run_c(setup, generated_root=c_model.generated_root, build_root=c_model.build_root)
    t, omega, fault = log.col("t"), log.block("omega"), log.col("fault").astype(int)
    # the cycle starts where the commands begin to jump: a tenth of the oscillation monitor's step
    jumps = np.abs(np.diff(omega, axis=0)).max(axis=1) > 0.1 * config.monitors.oscillation_step
    start = t[1 + np.argmax(jumps)]
    flagged = t[np.argmax(fault & FAULT_OSCILLATION)]
    assert np.any(fault & FAULT_OSCILLATION) and 0 <= flagged - start <= 0.1, (start, flagged)
    assert np.all(omega[t > flagged] == 0)   # stopped, and it stays stopped
    monkeypatch.setattr(c_backend, "default_generated_root", lambda cfg: c_model.generated_root)
    monkeypatch.setattr(build_module, "default_build_dir", lambda name: c_model.build_root / name)
    code = main(["run", "ok-straight", "--backend", "c", "--plant", "delay2-uncompensated", "--json", "--no-plots",
                 "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert code == EXIT_STOPPED and "the run ended with the robot stopped" in captured.err
    assert json.loads(captured.out)["fault_bits"] & FAULT_OSCILLATION


# each kind of perturbation once (a told delay and lag with noise, quantised encoders, slip under
# odometry, a stopping fault): every plant of the table agrees the same way, and each is compared
# to the bit over its first periods in tests/firmware_sim; the whole table in Python is a command
AGREEMENT_ROWS = ("ideal", "delay1-lag5-noise", "encoders", "slip-odometry", "delay2-uncompensated")


def test_python_agrees_with_c_on_every_kind_of_row(config, c_rows, tmp_path):
    some = dataclasses.replace(config, plants={k: v for k, v in config.plants.items() if k in AGREEMENT_ROWS})
    assert set(some.plants) == set(AGREEMENT_ROWS)
    python = {s.name: s.to_json() for s in run_robustness(some, backend="python", jobs=2, out_dir=tmp_path,
                                                           say=lambda msg: None)}
    for name in AGREEMENT_ROWS:
        row = c_rows[name]
        for key in KEYS:
            a, b = python[name][key], row[key]
            if isinstance(a, float):   # r by Pinocchio in Python, by the generated C there: 1e-15 apart
                assert a == pytest.approx(b, rel=1e-9, abs=1e-15), (name, key)
            else:
                assert a == b, (name, key)


def test_a_plant_that_faults_and_does_not_expect_it_fails_the_sweep_with_exit_4(config, tmp_path,
                                                                                 monkeypatch, capsys):
    # the shipped sweep passes (c_rows: exit 0) because delay2-uncompensated expects its oscillation;
    # the same plant told to expect nothing, and one expecting a fault it does not raise, fail it
    plants = {"ideal": dataclasses.replace(config.plant("ideal"), expect=("fault",)),
              "delay2-uncompensated": dataclasses.replace(config.plant("delay2-uncompensated"), expect=()),
              "lag5": config.plant("lag5")}
    monkeypatch.setattr(robustness, "load_config", lambda source: dataclasses.replace(config, plants=plants))
    # its plants are not the shipped ones, so neither is its generated C: its own folders, never the
    # session's c_model, which other workers' tests are reading and building meanwhile
    monkeypatch.setattr(c_backend, "default_generated_root", lambda cfg: tmp_path / "generated")
    monkeypatch.setattr(build_module, "default_build_dir", lambda name: tmp_path / "build" / name)
    code = main(["robustness", "--backend", "c", "--jobs", "2", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert code == EXIT_OFF_PATH, captured.err
    rows = {line.split("|")[1].strip(" `"): line.split("|")[-2].strip() for line in captured.out.splitlines()
            if line.startswith("| `")}
    assert rows["lag5"] == "yes"
    assert rows["ideal"] == "**no**: expected a fault, raised none"
    assert rows["delay2-uncompensated"].startswith("**no**: raised fault tracking, oscillation; max error ")
    last = captured.err.strip().splitlines()[-1]
    assert last.startswith("pcvcc robustness: 2 of 3 plants did otherwise than expected: ") and "lag5" not in last
    saved = {r["name"]: r for r in json.loads((tmp_path / "robustness.json").read_text())["scenarios"]}
    assert saved["lag5"]["failed"] is None and saved["ideal"]["failed"] and saved["delay2-uncompensated"]["failed"]


def test_an_expectation_no_run_can_judge_is_refused_in_one_line_before_any_run(config, monkeypatch, tmp_path,
                                                                                capsys):
    plants = {"ideal": dataclasses.replace(config.plant("ideal"), expect=("oscilation",))}
    monkeypatch.setattr(robustness, "load_config", lambda source: dataclasses.replace(config, plants=plants))
    code = main(["robustness", "--backend", "c", "--out", str(tmp_path / "res")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "plants.ideal.expect: unknown expectation 'oscilation'" in err and "\n" not in err
    assert not (tmp_path / "res").exists()
