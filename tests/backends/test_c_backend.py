"""Tests of pcvcc.backends.c and `pcvcc run --backend c`: the C run goes through the same
session (metrics, JSON, log) as the Python one, and each model's C lives where it should."""

from __future__ import annotations

import json

from pcvcc.cli import main
from pcvcc.codegen import build as build_module
from pcvcc.codegen.generate import default_generated_root
from pcvcc.locations import checkout_root
from pcvcc.config import load_config
from pcvcc.backends import c as c_backend
from pcvcc.tasks.log import RunLog
from pcvcc.runs.metrics import run_metrics


def test_run_backend_c_prints_and_writes_the_python_backends_summary(config, c_model, tmp_path, capsys,
                                                                      monkeypatch):
    # the session's C comes from the session fixture's folders, not the checkout's
    monkeypatch.setattr(c_backend, "default_generated_root", lambda cfg: c_model.generated_root)
    monkeypatch.setattr(build_module, "default_build_dir", lambda name: c_model.build_root / name)
    assert main(["run", "ok-straight", "--backend", "c", "--json", "--no-plots", "--out", str(tmp_path)]) == 0
    printed = json.loads(capsys.readouterr().out)
    folder = tmp_path / config.name / "ok-straight-pcvcc-c"
    assert json.loads((folder / "results.json").read_text()) == printed
    log = RunLog.read(folder / "log.npz")
    # with the figures' half a megabyte (tests/runs/test_plots.py), a 10 s run's folder stays under 3 MB
    assert (folder / "log.npz").stat().st_size < 2_500_000
    assert {k: printed[k] for k in run_metrics(log, config.task("ok-straight"))} == run_metrics(
        log, config.task("ok-straight"))
    assert (printed["backend"], printed["steps"], printed["rate_hz"]) == ("c", 10000, 1000.0)
    assert printed["c_timing"]["calls"] == 10001 and printed["c_timing"]["model"] == "sim"


def test_default_config_uses_the_committed_tree_and_any_other_model_the_build_folder(config):
    root = checkout_root()
    assert default_generated_root(config) == root / "generated"
    assert default_generated_root(config.at_rate(500.0)) == root / "build" / "generated"
    assert default_generated_root(load_config("pcvcc:experiment.toml")) == root / "build" / "generated"
