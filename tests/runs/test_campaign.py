"""`pcvcc campaign` (issue 20): a small grid of sensor specs x seeds on a 2-worker dask
LocalCluster with the C backend; each row is the run of that plant alone, bit for bit, as a
[plants.NAME] table of the same datasheet specs runs through `pcvcc run --backend c`."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math

import pytest

from pcvcc.backends import c as c_backend
from pcvcc.cli import EXIT_OFF_PATH, EXIT_STOPPED, main
from pcvcc.codegen import build as build_module
from pcvcc.config import load_config
from pcvcc.config.load import load_campaign
from pcvcc.config.schema import Campaign, GridExpect
from pcvcc.runs.campaign import FIGURES, KEYS, Point, expectations, grid, run_campaign
from pcvcc.runs.grid_expect import judge

BITS = (12, 16)
NOISE = 1e-4
SEEDS = (1, 2)
CAMPAIGN = Campaign(task="ok-straight", encoder_bits=BITS, pose_noise=(NOISE,), seeds=SEEDS)


@pytest.fixture(scope="module")
def roots(tmp_path_factory):
    """The campaign's and the reference's generated C and builds, away from the checkout's."""
    root = tmp_path_factory.mktemp("campaign-c")
    return root / "generated", root / "build"


@pytest.fixture()
def c_roots(roots, monkeypatch):
    """The CLI's C backend pointed at `roots` (it generates and builds in the client process)."""
    monkeypatch.setattr(c_backend, "default_generated_root", lambda cfg: roots[0])
    monkeypatch.setattr(build_module, "default_build_dir", lambda name: roots[1] / name)
    return roots


@pytest.fixture(scope="module")
def rows(config, roots):
    """The campaign on an existing 2-worker cluster, reached by its address (--scheduler)."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        return run_campaign(config, CAMPAIGN, scheduler=cluster.scheduler_address, generated_root=roots[0],
                            build_root=roots[1], progress=False, say=lambda msg: None)


def test_one_row_per_grid_point_with_the_required_keys_in_grid_order(rows):
    assert [(r["encoder_bits"], r["pose_noise"], r["seed"]) for r in rows] == \
        [(b, NOISE, s) for b in BITS for s in SEEDS]
    assert [r["plant"] for r in rows] == [p.name for p in grid(CAMPAIGN)]
    for r in rows:
        assert tuple(r) == KEYS
        assert r["encoder_rad"] == 2 * math.pi / 2 ** r["encoder_bits"]
        assert r["steps"] == 10000 and r["max_track_err"] > 0 and r["chatter_rms"] > 0


def test_the_seed_reaches_the_plant_s_noise(rows):
    by = {(r["encoder_bits"], r["seed"]): r for r in rows}
    for bits in BITS:
        assert by[bits, 1]["max_track_err"] != by[bits, 2]["max_track_err"]


@pytest.mark.parametrize("bits,seed", [(12, 2), (16, 1)])
def test_each_row_is_that_plant_run_alone_through_pcvcc_run_bit_for_bit(rows, c_roots, tmp_path, capsys, bits, seed):
    # the same datasheet specs as a config's plant table says them (the law told the same)
    rad = repr(2 * math.pi / 2 ** bits)
    cfg = tmp_path / "ref.toml"
    cfg.write_text(f'name = "camp_ref"\nextends = "pcvcc:sim.toml"\n[plants.sensors]\nencoder_rad = {rad}\n'
                   f"pose_noise = [{NOISE!r}, {NOISE!r}, {NOISE!r}]\nseed = {seed}\n"
                   f"controller = {{ encoder_rad = {rad}, pose_noise = [{NOISE!r}, {NOISE!r}, {NOISE!r}] }}\n")
    code = main(["run", "ok-straight", "--backend", "c", "--plant", "sensors", "--config", str(cfg), "--json",
                 "--no-plots", "--no-prerun", "--out", str(tmp_path / "res")])
    alone = json.loads(capsys.readouterr().out)
    row = next(r for r in rows if r["encoder_bits"] == bits and r["seed"] == seed)
    assert {k: alone[k] for k in FIGURES} == {k: row[k] for k in FIGURES}
    assert alone["final_fault"] == row["final_fault"] and alone["steps"] == row["steps"]
    assert code == (EXIT_STOPPED if row["stopped"] else EXIT_OFF_PATH if row["max_track_err"] > 1e-3 else 0)


def test_json_prints_one_object_and_writes_the_json_and_the_figure_and_a_failing_row_exits_4(c_roots, tmp_path):
    # 4-bit encoders (0.39 rad) cannot hold the hands within a millimetre: that row fails the campaign
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["campaign", "--encoder-bits", "4,16", "--pose-noise", repr(NOISE),
                     "--seeds", "1", "--steps", "500", "--workers", "2", "--json", "--out", str(tmp_path)])
    assert code == EXIT_OFF_PATH, err.getvalue()
    obj = json.loads(out.getvalue())
    assert json.loads((tmp_path / "campaign.json").read_text()) == obj
    assert (tmp_path / "campaign.png").stat().st_size > 10_000
    assert obj["task"] == "ok-straight" and obj["backend"] == "c" and obj["steps"] == 500 and obj["grids"] == {}
    assert [(p["encoder_bits"], p["seed"], p["steps"]) for p in obj["points"]] == [(b, 1, 500) for b in (4, 16)]
    assert [s["seeds"] for s in obj["specs"]] == [1, 1]
    coarse, fine = obj["points"]
    assert coarse["failed"] and (coarse["fault_bits"] or coarse["max_track_err"] > coarse["max_err_allowed"])
    assert fine["failed"] is None and fine["fault_bits"] == 0
    assert "campaign: 100% (2/2 runs" in err.getvalue()
    last = err.getvalue().strip().splitlines()[-1]
    assert last == f"pcvcc campaign: 1 of 2 runs did otherwise than expected: {coarse['plant']} ({coarse['failed']})"


def test_the_default_campaign_crosses_the_servo_lag_with_encoders_and_with_the_localiser(config):
    campaign = load_campaign(config)
    names = {p.name for p in grid(campaign)}
    lags, bits, noise = (0.0, 0.005, 0.01, 0.02, 0.05), (12, 14, 16, 18, 20), (1e-5, 1e-4, 1e-3)
    assert campaign.seeds == (1, 2, 3)
    for seed in campaign.seeds:
        for lag in lags:
            assert all(Point(b, None, None, lag, seed).name in names for b in bits)
            assert all(Point(None, n, None, lag, seed).name in names for n in noise)
        assert Point(16, None, None, 0.01, seed, accel_limit=2.0).name in names   # the acceleration axis
    assert len(names) == len(grid(campaign))   # a point in two grids runs once
    # the law is told the truth: the plant's lag is what its controller settings say
    point = Point(16, None, None, 0.01, 1, accel_limit=2.0)
    plant = point.plant(config)
    assert plant.lag_s == plant.controller.lag_s == (0.01,) * config.n_omega
    assert plant.accel_limit == (2.0,) * config.n_omega
    assert getattr(plant.controller, "accel_limit", plant.accel_limit) == plant.accel_limit


def test_an_axis_on_the_command_line_is_the_grid_and_grid_picks_named_ones(config):
    given = load_campaign(config, {"lag_s": [0.0, 0.01], "encoder_bits": 16})
    assert given.grids == () and [(p.encoder_bits, p.lag_s) for p in grid(given)][::3] == [(16, 0.0), (16, 0.01)]
    picked = load_campaign(config, {"grid": ["accel"]})
    assert [n for n, _ in picked.grids] == ["accel"] and not picked.varied
    assert {p.accel_limit for p in grid(picked)} == {None, 2.0, 5.0}


@pytest.mark.parametrize("table,args,named", [
    ("encoder_bits = [12, \"x\"]", [], "campaign.encoder_bits"),
    ("encoder_bits = [12, 12]", [], "campaign.encoder_bits"),
    ("pose_noise = -1e-4", [], "campaign.pose_noise"),
    ("bits = [12]", [], "campaign.bits: unknown key"),
    ("task = \"figure-eight\"", [], "campaign.task: unknown task 'figure-eight'"),
    ("seeds = 0", [], "campaign.seeds"),
    ("encoder_bits = [12]", ["--delay-periods", "3"], "--delay-periods"),
    ("encoder_bits = [12]", ["--steps", "0"], "--steps"),
    ("encoder_bits = [12]", ["--grid", "nosuch"], "--grid: unknown grid nosuch"),
    ("[campaign.grids.g]\nlag = [0.01]", [], "campaign.grids.g.lag: unknown key"),
    ("[campaign.grids.g]\naccel_limit = [-1.0]", [], "campaign.grids.g.accel_limit"),
    # an expectation no run can judge: a twin axis the grid does not vary from 0, a factor below 1
    ("[campaign.grids.g]\nlag_s = [0.01, 0.02]\nexpect = { twin = \"lag_s\", within = 3.0 }", [],
     "campaign.grids.g.expect.twin: must name an axis this grid varies with a 0"),
    ("[campaign.grids.g]\nlag_s = [0.0, 0.01]\nexpect = { twin = \"encoder_bits\", within = 3.0 }", [],
     "campaign.grids.g.expect.twin"),
    ("[campaign.grids.g]\nlag_s = [0.0, 0.01]\nexpect = { twin = \"lag_s\", within = 0.5 }", [],
     "campaign.grids.g.expect.within: must be a number >= 1"),
    ("[campaign.grids.g]\nlag_s = [0.0, 0.01]\nexpect = { twin = \"lag_s\" }", [], "twin and within go together"),
    ("[campaign.grids.g]\nlag_s = [0.0, 0.01]\nexpect = { max_chatter = 0 }", [], "campaign.grids.g.expect.max_chatter"),
    ("[campaign.grids.g]\nlag_s = [0.0, 0.01]\nexpect = { factor = 3 }", [], "campaign.grids.g.expect.factor: unknown key"),
    ("lag_s = [0.0, 0.01]\nexpect = \"fault\"", [], "campaign.expect: must be a table"),
])
def test_a_bad_campaign_is_one_line_naming_the_key_before_anything_runs(tmp_path, capsys, table, args, named):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(f'name = "bad"\nextends = "pcvcc:sim.toml"\n[campaign]\n{table}\n')
    code = main(["campaign", "--config", str(cfg), "--out", str(tmp_path / "res"), *args])
    err = capsys.readouterr().err
    assert code == 2 and named in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize("point,table", [
    (Point(12, 1e-4, None, None, 2), "encoder_rad = {rad}\npose_noise = [1e-4, 1e-4, 1e-4]\nseed = 2\n"
                                     "controller = {{ encoder_rad = {rad}, pose_noise = [1e-4, 1e-4, 1e-4] }}"),
    (Point(None, None, 1, 0.005, 1), "delay_periods = 1\nlag_s = 0.005\ncontroller = { delay_periods = 1, lag_s = 0.005 }"),
    (Point(20, 0.0, 2, 0.0, 3), "encoder_rad = {rad}\npose_noise = [0.0, 0.0, 0.0]\ndelay_periods = 2\nseed = 3\n"
                                "controller = {{ encoder_rad = {rad}, pose_noise = [0.0, 0.0, 0.0], delay_periods = 2, "
                                "lag_s = 0.0 }}"),
])
def test_a_grid_point_is_the_plant_a_plants_table_of_the_same_specs_loads(config, tmp_path, point, table):
    rad = repr(point.encoder_rad)
    cfg = tmp_path / "ref.toml"
    cfg.write_text(f'name = "camp_ref"\nextends = "pcvcc:sim.toml"\n[plants.sensors]\n'
                   + (table.format(rad=rad) if "{rad}" in table else table) + "\n")
    loaded = load_config(cfg).plants["sensors"]
    made = point.plant(config)
    assert dataclasses.replace(made, name="sensors", description=loaded.description) == loaded


def test_the_grid_meets_issue_20s_bounds(rows):
    # the law designed from the datasheet alone, no gain_*: no fault, little chatter; 12-bit
    # encoders within 1.5 mm, and a 1e-4 localiser within 9e-5 m even with 16-bit encoders on top
    for r in rows:
        assert r["fault_bits"] == 0 and r["chatter_rms"] <= 0.05, r
        assert r["max_track_err"] <= {12: 1.5e-3, 16: 9e-5}[r["encoder_bits"]], r


def test_log_mcap_writes_each_run_s_log_as_run_mcap_that_decodes(c_roots, tmp_path):
    # `campaign --log mcap`: every grid point's run.mcap under OUT/runs/<plant>/, one message per log
    # row on the joints' topics, stamped in simulation time (the rule of pcvcc.runs.mcap_log)
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from pcvcc.runs.mcap_log import TOPICS

    steps, out = 200, tmp_path / "camp"
    with contextlib.redirect_stdout(io.StringIO()) as text, contextlib.redirect_stderr(io.StringIO()):
        code = main(["campaign", "--encoder-bits", "14,16", "--pose-noise", repr(NOISE), "--seeds", "1",
                     "--steps", str(steps), "--workers", "2", "--log", "mcap", "--out", str(out)])
    assert code == 0
    obj = json.loads((out / "campaign.json").read_text())
    assert f"run logs: {out.resolve() / 'runs'}/<plant>/run.mcap" in text.getvalue()
    h = 1.0 / load_config("pcvcc:sim.toml").rate_hz
    for point in obj["points"]:
        counts, last = dict.fromkeys(TOPICS, 0), 0
        with open(out / "runs" / point["plant"] / "run.mcap", "rb") as fh:
            for _, channel, message, decoded in make_reader(fh, decoder_factories=[DecoderFactory()]) \
                    .iter_decoded_messages():
                counts[channel.topic] += 1
                assert message.log_time == decoded.header.stamp.sec * 10 ** 9 + decoded.header.stamp.nanosec
                last = max(last, message.log_time)
        assert counts["/joints/state"] == counts["/joints/command"] == counts["/hand_left/position"] == steps + 1
        assert counts["/diagnostics"] >= 1
        assert last == round(steps * h * 1e9)


def _row(plant, lag, err, chatter=0.001, bits=12, seed=1, fault=0):
    return dict(plant=plant, encoder_bits=bits, encoder_rad=2 * math.pi / 2 ** bits, pose_noise=0.0, delay_periods=0,
                lag_s=lag, accel_limit=0.0, seed=seed, max_track_err=err, chatter_rms=chatter, fault_bits=fault)


def test_a_grid_row_is_judged_against_its_twin_the_twins_against_run_max_err_and_every_row_by_its_chatter():
    lagged = GridExpect(twin="lag_s", within=3.0, max_chatter=0.01)
    rows = [_row("b12-l0-s1", 0.0, 8e-4), _row("b12-l0-s2", 0.0, 9e-4, seed=2),      # the twin: worst 9e-4
            _row("b12-l5-s1", 0.005, 2.5e-3), _row("b12-l5-s2", 0.005, 2.65e-3, seed=2),  # over 1 mm, within 3 x 9e-4
            _row("b12-l20", 0.02, 2e-3, chatter=0.02),                                   # too much chatter
            _row("b12-l50", 0.05, 2e-3, fault=64),                                       # a fault
            _row("b14-l0", 0.0, 1.2e-3, bits=14), _row("b14-l5", 0.005, 3.7e-3, bits=14),  # twin over 1 mm; 3.08 x
            _row("b16-l0", 0.0, 1e-5, bits=16), _row("b16-l5", 0.005, 2.9e-5, bits=16)]   # b16-l5 also in a grid
    expects = {r["plant"]: [lagged] for r in rows}
    expects["b16-l5"] = [lagged, None]   # ... and one without expect (run.max_err): the tighter, 3 x 1e-5, is its bound
    judge(rows, expects, 1e-3)
    by = {r["plant"]: r for r in rows}
    assert by["b12-l0-s2"]["failed"] is None and by["b12-l0-s2"]["max_err_allowed"] == 1e-3
    assert by["b12-l5-s1"]["failed"] is None and by["b12-l5-s2"]["failed"] is None
    assert by["b12-l5-s1"]["max_err_allowed"] == pytest.approx(2.7e-3) and "lag_s = 0 twin" in by["b12-l5-s1"]["bound_from"]
    assert by["b12-l20"]["failed"] == "chatter_rms 0.0200 rad/s over 0.01"
    assert by["b12-l50"]["failed"] == "raised fault oscillation"
    assert by["b14-l0"]["failed"] == "max error 0.0012 m over run.max_err 0.001 m"
    assert by["b14-l5"]["failed"].startswith("max error 0.0037 m over 3 x its lag_s = 0 twin's 0.0012 m")
    assert by["b16-l5"]["failed"] is None and by["b16-l5"]["max_err_allowed"] == pytest.approx(3e-5)
    by["b16-l5"]["max_track_err"] = 3.1e-5
    judge(rows, expects, 1e-3)
    assert by["b16-l5"]["failed"] and by["b16-l5"]["max_chatter_allowed"] == 0.01


def test_the_default_grids_declare_the_lag_rows_bound_as_three_times_their_lag_0_twin(config):
    campaign = load_campaign(config)
    grids = dict(campaign.grids)
    for name in ("encoders", "localiser"):
        assert grids[name].expect == GridExpect(twin="lag_s", within=3.0, max_chatter=0.01)
    assert grids["accel"].expect == GridExpect(max_chatter=0.01)
    shared = expectations(campaign)[Point(16, None, None, 0.01, 1).name]   # in the encoders and accel grids
    assert shared == [grids["encoders"].expect, grids["accel"].expect]
