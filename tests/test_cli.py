"""The `pcvcc` command: --list, one JSON object with --json, and clear errors that leave nothing
written."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from pcvcc.cli import main


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "pcvcc", *args], capture_output=True, text=True, cwd=cwd)


def test_run_list_names_every_task(config, capsys):
    assert main(["run", "--list"]) == 0
    out = capsys.readouterr().out
    for name in config.tasks:
        assert name in out


def test_json_prints_exactly_one_object_with_the_required_keys_and_progress_on_stderr(tmp_path):
    done = _run("run", "adjust", "--json", "--no-plots", "--out", str(tmp_path), "--rate", "250")
    assert done.returncode == 0, done.stderr
    obj = json.loads(done.stdout)          # the whole of stdout is one JSON object
    for key in ("x_sl_err", "y_sl_err", "max_abs_mu", "theta_l_err", "theta_r_err", "max_track_err",
                "final_track_err", "max_abs_omega", "steps", "rate_hz", "backend", "scheme", "task", "plant",
                "chatter_rms", "bound_share", "fault_bits", "fault_periods", "final_fault"):
        assert key in obj, key
    assert obj["steps"] == 2500 and obj["rate_hz"] == 250.0 and obj["task"] == "adjust"
    assert obj["fault_bits"] == obj["final_fault"] == 0 and set(obj["fault_periods"].values()) == {0}
    assert "100%" in done.stderr
    assert (tmp_path / "sim" / "adjust-pcvcc-python" / "log.npz").is_file()


def test_a_config_without_a_name_builds_and_writes_under_its_file_stem(tmp_path, monkeypatch):
    """Outside a checkout, where pcvcc puts what it makes is the current folder: generated C in
    build/generated/<stem>, the build in build/<stem>, the results in results/<stem> (never the
    default config's sim/)."""
    from pcvcc import locations

    (tmp_path / "my-robot.toml").write_text('extends = "pcvcc:sim.toml"\n')
    monkeypatch.setattr(locations, "checkout_root", lambda: None)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "adjust", "--backend", "c", "--config", "my-robot.toml", "--no-plots"]) == 0
    assert (tmp_path / "build" / "generated" / "my_robot" / "my_robot_resolved.json").is_file()
    assert (tmp_path / "build" / "my_robot" / "my_robot_harness").is_file()
    assert (tmp_path / "results" / "my_robot" / "adjust-pcvcc-c" / "log.npz").is_file()
    assert sorted(p.name for p in (tmp_path / "build").iterdir()) == ["generated", "my_robot"]
    assert [p.name for p in (tmp_path / "results").iterdir()] == ["my_robot"]


def test_export_ssp_writes_where_the_ssp_backend_does_by_default(monkeypatch, capsys):
    """build/ssp/<config>-<task>-<plant>.ssp (the generation and the export stubbed: only where
    the command puts it is asked here; tests/backends/test_ssp.py exports real ones)."""
    from pcvcc.backends import c as backend_c
    from pcvcc.codegen import ssp_export
    from pcvcc.locations import work_root

    written = []
    monkeypatch.setattr(backend_c, "generate_for", lambda setup: (work_root() / "generated" / "sim", "sim"))
    monkeypatch.setattr(ssp_export, "export_ssp", lambda config, gen_dir, out, **kw: written.append(out) or out)
    assert main(["export-ssp", "ok-straight", "--plant", "delay1"]) == 0
    assert written == [work_root() / "build" / "ssp" / "sim-ok-straight-delay1.ssp"]
    assert capsys.readouterr().out.strip() == str(written[0])


def test_unknown_task_is_an_error_listing_the_valid_ones_and_writes_nothing(tmp_path):
    done = _run("run", "figure-eight", "--out", str(tmp_path / "res"))
    assert done.returncode == 2
    assert "unknown task 'figure-eight'" in done.stderr and "ok-straight" in done.stderr
    assert not (tmp_path / "res").exists()


def test_bad_config_value_is_one_error_naming_field_value_and_allowed(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('name = "bad"\nextends = "pcvcc:sim.toml"\n[platform]\nr_w = -0.1\n')
    done = _run("run", "ok-straight", "--config", str(cfg), "--out", str(tmp_path / "res"))
    assert done.returncode == 2
    assert "platform.r_w: must be > 0, got -0.1" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize("rate", ["0", "-100", "nan"])
def test_non_positive_rate_is_an_error(tmp_path, rate):
    done = _run("run", "ok-straight", "--rate", rate, "--out", str(tmp_path / "res"))
    assert done.returncode == 2 and "rate" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "res").exists()


def test_check_model_reports_the_route_and_passes():
    done = _run("check-model", "--samples", "10")
    assert done.returncode == 0, done.stderr
    assert "symbolic kinematics via" in done.stdout and "FAIL" not in done.stdout


def test_check_model_help_says_only_the_kinematics_decide_its_exit_status():
    from pcvcc.cli import _parser

    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    text = " ".join(sub.choices["check-model"].format_help().split())
    assert "exit status: 0 when the kinematics agree" in text and "Only the kinematics decide it" in text
    assert "a pre-run that refuses a path does not change the exit status" in text


def test_a_run_off_its_path_by_more_than_the_configured_accuracy_exits_4_in_one_line(tmp_path):
    """At 100 Hz the "OK" is tracked to about 1.2e-4 m, with no fault: exit 0 under the default
    1 mm, exit 4 when the config asks for 1e-5 m (the monitors, which want 1 cm, see nothing)."""
    strict = tmp_path / "strict.toml"
    strict.write_text('name = "strict"\nextends = "pcvcc:sim.toml"\n[run]\nmax_err = 1e-5\n')
    done = _run("run", "ok-straight", "--rate", "100", "--json", "--no-plots", "--no-prerun", "--config",
                str(strict), "--out", str(tmp_path))
    assert done.returncode == 4, done.stderr
    obj = json.loads(done.stdout)
    assert obj["final_fault"] == 0 and not obj["path_followed"] and obj["max_err_allowed"] == 1e-5
    line = [ln for ln in done.stderr.splitlines() if "path was not followed" in ln]
    assert len(line) == 1 and f"max |r_p - r| {obj['max_track_err']:.3g} m on the true state" in line[0]
    assert "above run.max_err = 1e-05 m" in line[0]
    assert 1e-5 < obj["max_track_err"] < 1e-3
    done = _run("run", "ok-straight", "--rate", "100", "--json", "--no-plots", "--no-prerun", "--out", str(tmp_path))
    assert done.returncode == 0 and json.loads(done.stdout)["path_followed"], done.stderr


def test_the_exit_codes_are_in_run_help():
    done = _run("run", "--help")
    assert done.returncode == 0
    text = " ".join(done.stdout.split())
    assert "3 a run ended with the robot stopped by a fault" in text and "4 a run that did not follow its path" in text


def test_every_option_of_every_command_says_what_it_does():
    """run/results/robustness --backend and check-model --samples had no help text."""
    from pcvcc.cli import _parser

    ap = _parser()
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    silent = [f"{name} {'/'.join(action.option_strings)}" for name, cmd in sub.choices.items()
              for action in cmd._actions if action.option_strings and not action.help]
    assert silent == []
    assert "the generated C harness" in " ".join(sub.choices["run"].format_help().split())


def test_results_go_beside_build_wherever_the_command_runs(tmp_path, monkeypatch):
    """Builds went to the checkout's build/ and results to the folder the command ran in."""
    from pcvcc.cli import _parser
    from pcvcc.locations import work_root

    monkeypatch.chdir(tmp_path)
    ap = _parser()
    for argv, folder in ((["run", "ok-straight"], "results"), (["results"], "results"),
                         (["robustness"], "results/robustness"), (["campaign"], "results/campaign"),
                         (["identify"], "results/identify")):
        assert ap.parse_args(argv).out == work_root() / folder
    assert work_root() != tmp_path   # the checkout's, not the current directory
