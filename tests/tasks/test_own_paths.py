"""Your own task (issue 23): paths from waypoints or a recorded CSV file, in every backend.

The carry (pcvcc:carry.toml): both hands, 0.3 m apart across, carry a box 0.4 m forward and
0.2 m up in 4 s, hold it 1 s and put it back in 4 s, by minimum-jerk segments; and the same
motion recorded at 100 Hz (carry.csv) through the clamped C2 spline. The C model of the carry
config is generated and built once for the module (its CSV path, a spline of 900 segments, is
most of the build); a whole 9 s run is the C harness's, the Python and FMU backends run its
first second.
"""

from __future__ import annotations

import dataclasses
import re
import zipfile

import casadi as ca
import numpy as np
import pytest

from pcvcc.backends.c import run_c
from pcvcc.backends.fmu import ControllerFmu, run_fmu
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task
from pcvcc.cli import main
from pcvcc.codegen.build import build
from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.codegen.fmu_export import export_fmu
from pcvcc.codegen.generate import generate
from pcvcc.config import load_config
from pcvcc.config.schema import PathSpec
from pcvcc.errors import ConfigError
from pcvcc.tasks.log import log_columns
from pcvcc.tasks.paths import clamped_spline, path_function
from pcvcc.tasks.segments import table_row

CARRY = "pcvcc:carry.toml"
ROWS = ((0.0, 0.0, 0.0, 0.0), (4.0, 0.4, 0.0, 0.2), (5.0, 0.4, 0.0, 0.2), (9.0, 0.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def carry():
    return load_config(CARRY)


@pytest.fixture(scope="module")
def carry_c(carry, tmp_path_factory):
    """The carry config's C, generated and built once: (generated root, build result)."""
    root = tmp_path_factory.mktemp("carry-c")
    report = generate(carry, root / "generated")
    return root / "generated", build(report.out_dir, root / "build" / carry.name, name=carry.name)


@pytest.fixture(scope="module")
def carry_runs(carry, carry_c):
    """Whole C runs of the waypoint carry and the recorded one."""
    gen_root, built = carry_c
    return {task: run_c(setup_task(carry, task), generated_root=gen_root, built=built)
            for task in ("carry", "carry-csv")}


def test_the_carry_config_is_what_the_readme_says(carry):
    task = carry.task("carry")
    assert task.path.kind == "waypoints" and task.path.interp == "min-jerk"
    assert task.path.l == task.path.r == ROWS
    setup = setup_task(carry, "carry")
    start = setup.r0.reshape(2, 3)
    np.testing.assert_allclose(start[0] - start[1], [0.0, 0.3, 0.0], rtol=0, atol=1e-9)
    # the recording is the waypoint path's offsets sampled at 100 Hz, written to the bit
    rec = carry.task("carry-csv").path
    assert rec.kind == "csv" and rec.interp == "spline" and len(rec.l) == 901
    wp = path_function(task.path, task.duration, np.zeros(6))
    for row_l, row_r in zip(rec.l, rec.r):
        assert row_l[0] == row_r[0] and row_l[0] == round(row_l[0] * 100) / 100
        assert np.asarray(wp(row_l[0])[0]).ravel().tolist() == list(row_l[1:] + row_r[1:])


def test_the_carry_runs_the_same_in_c_python_and_the_fmu_to_the_bit(carry, carry_c, first_second, tmp_path):
    gen_root, built = carry_c
    setup = first_second(carry, "carry")
    c = run_c(setup, generated_root=gen_root, built=built, steps=setup.steps)
    py = run_python(setup)
    assert c.data.shape == py.data.shape == (1001, py.data.shape[1])
    # state, commands, the path, faults: to the bit. The logged hand points r (and |r_p - r|) are
    # each side's own forward kinematics of the same q (the C's generated measurement, Python's
    # plant), an ulp or two apart (2.3e-16 m), for the paper's tasks too
    logged = [j for j, name in enumerate(log_columns(carry.m)) if name.startswith("r[") or name == "track_err"]
    rest = np.setdiff1d(np.arange(py.data.shape[1]), logged)
    assert c.data[:, rest].tobytes() == py.data[:, rest].tobytes()
    np.testing.assert_allclose(c.data[:, logged], py.data[:, logged], rtol=0, atol=4.5e-16)
    # the task by its name in the FMU's task enumeration, from the same generated C
    fmu = export_fmu(gen_root / carry.name, tmp_path / "carry.fmu", name=carry.name)
    with zipfile.ZipFile(fmu.path) as zf:
        xml = zf.read("modelDescription.xml").decode()
    assert '<Item name="carry" value="7"' in xml and '<Item name="carry-csv" value="8"' in xml
    log = run_fmu(setup, ControllerFmu(gen_dir=gen_root / carry.name, path=fmu.path))
    assert log.data.tobytes() == py.data.tobytes()
    assert np.ptp(py.col("r_p[1]")) > 0.01   # it moved: 4 cm in its first second


@pytest.mark.parametrize("task", ["carry", "carry-csv"])
def test_the_compiled_path_is_casadis_to_the_bit_at_every_knot_between_and_after(carry, carry_c, task):
    """The segment looked up in C (a binary search) is the one CasADi's evaluation (the Python
    backend's) finds: at each knot (where the search must pick the later segment), just before
    it, between knots, before the start and past the last point."""
    gen_root, built = carry_c
    setup = setup_task(carry, task)
    compiled = CompiledFunction(load_library(built.library), f"carry_path_{task.replace('-', '_')}")
    knots = np.asarray(setup.task.path.l, dtype=float)[:, 0]
    times = np.r_[knots, np.nextafter(knots, -np.inf), 0.5 * (knots[:-1] + knots[1:]), -0.25,
                  knots[-1] + 0.5, 1e6, np.linspace(0, setup.task.duration, 1777)]
    for t in times:
        want = [np.asarray(v).ravel() for v in setup.path(t)]
        got = compiled(t)
        assert all(g.tobytes() == w.tobytes() for g, w in zip(got, want)), f"t = {t!r}"


def test_the_lookup_picks_the_segment_a_time_is_in():
    knots = np.array([0.0, 0.5, 1.25, 3.0])
    table = np.arange(4.0)[:, None] * np.ones((1, 2))
    t = ca.MX.sym("t")
    row = ca.Function("row", [t], [table_row(t, knots, table)])
    for when, k in [(-1.0, 0), (0.0, 0), (0.49, 0), (0.5, 1), (1.25, 2), (2.99, 2), (3.0, 3), (4.0, 3), (1e9, 3)]:
        assert np.asarray(row(when)).ravel().tolist() == [k, k], when


def test_the_carry_tracks_to_3um_keeping_the_box_width_with_no_fault(carry_runs):
    log = carry_runs["carry"]
    assert not np.any(log.col("fault"))
    assert log.col("track_err").max() <= 3e-6
    r = log.block("r")
    width = np.linalg.norm(r[:, 0:3] - r[:, 3:6], axis=1)
    assert np.abs(width - width[0]).max() <= 1e-5 and abs(width[0] - 0.3) < 1e-9
    # it went there and back: 0.4 m forward and 0.2 m up, at rest in between
    r_p = log.block("r_p")
    np.testing.assert_allclose(r_p[4500] - r_p[0], [0.4, 0, 0.2] * 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r_p[-1], r_p[0], rtol=0, atol=1e-12)


def test_the_recorded_carry_tracks_within_1um_of_the_waypoint_run(carry_runs):
    wp, rec = carry_runs["carry"], carry_runs["carry-csv"]
    assert not np.any(rec.col("fault"))
    assert np.abs(rec.col("track_err") - wp.col("track_err")).max() <= 1e-6
    assert np.abs(rec.block("r") - wp.block("r")).max() <= 1e-6


def test_the_spline_is_c2_through_its_points_and_rests_at_both_ends():
    rng = np.random.default_rng(23)
    t = np.r_[0.0, np.cumsum(rng.uniform(0.05, 0.5, 11))]
    rows = np.c_[t, np.r_[np.zeros((1, 3)), rng.normal(0, 0.1, (11, 3))]]
    knots, coef = clamped_spline(rows)
    h = np.diff(knots)[:, None]
    # each segment's end: its value, slope and curvature, u = h
    ends = [coef[:, 0] + h * (coef[:, 1] + h * (coef[:, 2] + h * coef[:, 3])),
            coef[:, 1] + h * (2 * coef[:, 2] + 3 * h * coef[:, 3]), 2 * coef[:, 2] + 6 * h * coef[:, 3]]
    starts = [coef[:, 0], coef[:, 1], 2 * coef[:, 2]]
    np.testing.assert_allclose(coef[:, 0], rows[:-1, 1:], rtol=0, atol=0)
    np.testing.assert_allclose(ends[0][-1], rows[-1, 1:], rtol=0, atol=1e-14)
    for j in range(3):
        np.testing.assert_allclose(ends[j][:-1], starts[j][1:], rtol=0, atol=1e-11, err_msg=f"derivative {j}")
    assert not np.any(coef[0, 1]) and np.abs(ends[1][-1]).max() < 1e-14
    # the symbolic path: the same spline, at rest after its last point, offsets times path.scale
    spec = PathSpec(kind="waypoints", interp="spline", scale=0.5, l=tuple(map(tuple, rows)), r=ROWS)
    f = path_function(spec, 10.0, np.ones(6))
    mid = 0.5 * (knots[3] + knots[4])
    u = mid - knots[3]
    want = coef[3, 0] + u * (coef[3, 1] + u * (coef[3, 2] + u * coef[3, 3]))
    np.testing.assert_allclose(np.asarray(f(mid)[0]).ravel()[:3], 1 + 0.5 * want, rtol=0, atol=1e-15)
    r_end, v_end, _ = (np.asarray(v).ravel() for v in f(knots[-1] + 1.0))
    np.testing.assert_array_equal(r_end[:3], 1 + 0.5 * rows[-1, 1:])
    assert not np.any(v_end[:3])
    # through a waypoint without stopping, where minimum-jerk rests
    rest = dataclasses.replace(spec, interp="min-jerk")
    g = path_function(rest, 10.0, np.ones(6))
    for k in range(1, len(knots) - 1):
        assert np.abs(np.asarray(f(knots[k])[1]).ravel()[:3]).max() > 1e-3
        assert np.abs(np.asarray(g(knots[k])[1]).ravel()[:3]).max() < 1e-12   # t / T rounds next to 1


@pytest.mark.parametrize("interp", ["min-jerk", "spline"])
def test_a_hand_whose_only_waypoint_is_its_start_stays_there(interp):
    spec = PathSpec(kind="waypoints", interp=interp, l=ROWS[:1], r=ROWS)
    f = path_function(spec, 9.0, np.ones(6))
    for t in (0.0, 2.0, 9.5):
        r_p, dr_p, ddr_p = (np.asarray(v).ravel() for v in f(t))
        assert r_p[:3].tolist() == [1.0] * 3 and not np.any(dr_p[:3]) and not np.any(ddr_p[:3])
    assert np.asarray(f(2.0)[0]).ravel()[3] > 1.1   # the other hand moves


def _carry_variant(tmp_path, text: str, csv: str | None = None):
    if csv is not None:
        (tmp_path / "rec.csv").write_text(csv)
    path = tmp_path / "c.toml"
    path.write_text(f'extends = "{CARRY}"\n{text}')
    return path


@pytest.mark.parametrize("paths,message", [
    ("l = [[0, 0, 0, 0], [4, 0.4, 0, 0.2], [3, 0, 0, 0]]\nr = [[0, 0, 0, 0]]",
     "tasks.carry.path.l: waypoint 3 at t = 3 s is not after waypoint 2 at t = 4 s (t must increase)"),
    ("r = [[0, 0, 0, 0], [1, 0.1, 0, 0]]\nl = [[0.5, 0, 0, 0], [1, 0.1, 0, 0]]",
     "tasks.carry.path.l: waypoint 1 is [0.5, 0.0, 0.0, 0.0]; the first must be [0, 0, 0, 0]"),
    ("r = [[0, 0, 0, 0], [1, 0.1, 0, 0]]\nl = [[0, 0, 0, 0], [1, 0.1, 0]]",
     "tasks.carry.path.l: waypoint 2 must be 4 finite numbers [t [s], x, y, z [m]], got [1, 0.1, 0]"),
])
def test_bad_waypoints_are_one_line_naming_the_key(tmp_path, paths, message):
    with pytest.raises(ConfigError, match=r"^invalid config .*:\n  [^\n]*$") as err:
        load_config(_carry_variant(tmp_path, f"[tasks.carry.path]\n{paths}\n"))
    assert message in str(err.value)


def test_a_path_that_names_its_kind_replaces_the_inherited_one_and_one_that_does_not_amends_it(tmp_path):
    rec = _csv(GOOD)
    cfg = load_config(_carry_variant(tmp_path, '[tasks.carry]\npath = { kind = "csv", file = "rec.csv" }\n'
                                               '[tasks.carry-csv.path]\nscale = 0.5\n', rec))
    assert cfg.task("carry").path.l == tuple(tuple(float(v) for v in row[:4]) for row in GOOD)
    assert cfg.task("carry-csv").path.scale == 0.5 and len(cfg.task("carry-csv").path.l) == 901


def test_a_hand_missing_is_one_line_naming_the_key(tmp_path):
    text = ('[tasks.lift]\nsolver = "tracking"\nduration = 2.0\npath = { kind = "waypoints", '
            'l = [[0, 0, 0, 0], [2, 0, 0, 0.1]] }\ngains = { lambda1 = 2.0, lambda2 = 100.0, lambda3 = 2.0, b = -1.0 }\n'
            'target = { x_p = 0.0, y_p = 0.0, theta_lp = "initial", theta_rp = "initial" }\n')
    with pytest.raises(ConfigError, match=r"tasks\.lift\.path\.r: missing: the right hand's waypoints"):
        load_config(_carry_variant(tmp_path, text))


def _csv(rows: list[list[float]], header: str = "t,l_x,l_y,l_z,r_x,r_y,r_z") -> str:
    return header + "\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in rows)


GOOD = [[0, 0, 0, 0, 0, 0, 0], [0.5, 0.01, 0, 0, 0.01, 0, 0], [1.0, 0.02, 0, 0, 0.02, 0, 0]]


@pytest.mark.parametrize("csv,message", [
    (_csv(GOOD).replace("0.01,0.0,0.0,0.01", "0.01,nan,0.0,0.01"),
     "rec.csv line 3: l_y = 'nan' is not a finite number"),
    (_csv([row[:6] for row in GOOD], "t,l_x,l_y,l_z,r_x,r_y"), "rec.csv line 1: the header has no column r_z"),
    (_csv([GOOD[0], GOOD[2], GOOD[1]]),
     "rec.csv line 4 at t = 0.5 s is not after line 3 at t = 1 s (t must increase)"),
    (_csv(GOOD[:1]), "rec.csv has 1 row of samples, needs at least 2"),
    (_csv(GOOD[1:]), "rec.csv line 2 is [0.5, 0.01, 0.0, 0.0]; the first must be [0, 0, 0, 0]"),
    # a row cut short (its last cells lost) names the row and the columns it lacks
    (_csv(GOOD).replace("0.5,0.01,0.0,0.0,0.01,0.0,0.0", "0.5,0.01,0.0"),
     "rec.csv line 3 is short: 3 of the header's 7 columns, no l_z, r_x, r_y, r_z"),
])
def test_a_malformed_csv_is_one_line_naming_the_file_and_row_and_exit_2(tmp_path, capsys, csv, message):
    cfg = _carry_variant(tmp_path, '[tasks.carry]\npath = { kind = "csv", file = "rec.csv" }\n', csv)
    assert main(["run", "carry", "--config", str(cfg), "--no-plots", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.startswith("  ")]) == 1   # one problem, one line
    assert not (tmp_path / "out").exists()


def test_a_missing_csv_is_named(tmp_path):
    cfg = _carry_variant(tmp_path, '[tasks.carry]\npath = { kind = "csv", file = "gone.csv" }\n')
    with pytest.raises(ConfigError, match=f"tasks.carry.path.file: file not found: {tmp_path / 'gone.csv'}"):
        load_config(cfg)


def test_a_segment_faster_than_the_robot_is_refused_before_the_run_naming_it(tmp_path, capsys):
    step = "[[0, 0, 0, 0], [1, 0, 0, 0], [1.1, 0.5, 0, 0], [2, 0.5, 0, 0]]"
    cfg = _carry_variant(tmp_path, f"[tasks.carry.path]\nl = {step}\nr = {step}\n")
    assert main(["run", "carry", "--config", str(cfg), "--no-plots", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "task 'carry' refused before the run: the hands cannot follow the path" in err
    # both hands follow the same waypoints: which leaves first by more is decided by rounding
    assert re.search(r"in the (left|right) hand's segment from t = 1 s to t = 1\.1 s "
                     r"\(waypoints 2 and 3: 0\.5 m in 0\.1 s\)", err), err
    assert not (tmp_path / "out").exists()


def test_path_scale_applies_to_both_hands_offsets(carry):
    task = carry.task("carry")
    start = np.arange(6.0)
    full = path_function(task.path, task.duration, start)
    half = path_function(dataclasses.replace(task.path, scale=0.5), task.duration, start)
    for t in (1.0, 4.5, 7.0):
        (r_f, *d_f), (r_h, *d_h) = ([np.asarray(v).ravel() for v in f(t)] for f in (full, half))
        np.testing.assert_allclose(r_h - start, 0.5 * (r_f - start), rtol=0, atol=1e-15)
        for a, b in zip(d_f, d_h):
            np.testing.assert_allclose(b, 0.5 * a, rtol=0, atol=1e-15)
