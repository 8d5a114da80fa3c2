"""What `pcvcc run` and `pcvcc results` print says what was measured: plant and backend in the
title, the paper's Table 2 only beside the runs it was measured on, "(no path)" where there is
none, the faults, 120 columns (wider on request)."""

from __future__ import annotations

import pytest

from pcvcc.runs import results
from pcvcc.runs.session import run_task


@pytest.fixture(scope="module")
def short_runs(config, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    return {(task, plant): run_task(config, task, rate_hz=100.0, out_dir=out, plots=False, progress=False,
                                    plant=plant, check=False)
            for task, plant in (("ok-straight", "ideal"), ("adjust", "ideal"), ("hexagon", "ideal"),
                                ("ok-straight", "delay1"))}


def test_the_paper_rows_stand_only_beside_the_ok_on_the_ideal_plant(short_runs):
    for (task, plant), res in short_runs.items():
        text = res.table()
        assert text.splitlines()[0] == f"{task} (pcvcc): {plant} plant, python backend, 100 Hz"
        assert ("paper PCVCC (Table 2)" in text) == (task == "ok-straight" and plant == "ideal"), (task, plant)


def test_a_task_without_a_path_prints_no_tracking_figure(short_runs):
    text = short_runs["adjust", "ideal"].table(wide=True)
    row = next(ln for ln in text.splitlines() if ln.startswith("this run"))
    assert row.count("(no path)") == 2 and "e+00" not in row.split("(no path)")[0][-14:]


def test_the_table_fits_120_columns_and_has_a_faults_column_and_wide_shows_the_rest(short_runs):
    res = short_runs["ok-straight", "ideal"]
    narrow, wide = res.table(), res.table(wide=True)
    assert max(len(ln) for ln in narrow.splitlines()) <= 120
    assert narrow.splitlines()[1].rstrip().endswith("faults") and narrow.splitlines()[3].endswith("  0")
    assert "max|omega|" in wide and "max|omega|" not in narrow


def test_results_says_k_of_n_and_labels_every_row(config, tmp_path, monkeypatch):
    """The table's logic on the short runs (the whole table is `pcvcc results`, 83 s)."""
    said = []
    monkeypatch.setattr(results, "run_task", lambda cfg, task, **kw: run_task(
        cfg, task, **{**kw, "rate_hz": 50.0, "plots": False, "progress": False, "check": False}))
    table = results.results_markdown(config, out_dir=tmp_path, say=said.append)
    n = len([r for r in results.ROWS if r[0] in config.tasks])
    assert said[0].startswith(f"pcvcc results: 1 of {n}: ok-straight (pcvcc") and said[-1].startswith(f"pcvcc results: {n} of {n}")
    lines = table.splitlines()
    labels = [ln.split(" | ")[0].removeprefix("| ") for ln in lines[2:]]
    assert labels[:4] == ["`ok-straight` pcvcc, ideal plant, python", "`ok-straight` min-norm, ideal plant, python",
                          "paper: PCVCC, Table 2 (its \"OK\")", "paper: VOA [5], Table 2 (its \"OK\")"]
    adjust = next(ln for ln in lines if ln.startswith("| `adjust` pcvcc"))
    assert adjust.count("(no path)") == 2 and lines[0].endswith("| faults |")
