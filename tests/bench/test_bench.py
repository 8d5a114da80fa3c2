"""`pcvcc bench --quick --json` runs and prints (and writes) one JSON object with the required keys.

Benchmarks are not tests: nothing here looks at a time. The bench reuses the session's
generated and built C model (tests/conftest.py), so only its timing programs are compiled.
"""

from __future__ import annotations

import json

from pcvcc.cli import main

REQUIRED = ("step_ops", "step_ns_median", "fastest_qp", "fastest_qp_ns_median", "speedup_vs_fastest_qp")


def test_bench_quick_json_runs_and_has_the_required_keys(c_model, tmp_path, capsys):
    out = tmp_path / "bench.json"
    root = c_model.generated_root.parent  # holds generated/sim and build/sim, the bench's layout
    assert main(["bench", "--quick", "--json", "--build-dir", str(root), "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert json.loads(out.read_text()) == printed
    missing = [k for k in REQUIRED if k not in printed]
    assert not missing, f"bench JSON lacks {missing}"
    assert isinstance(printed["step_ops"], int) and printed["step_ops"] > 0
    names = [row["name"] for row in printed["rows"]]
    for need in ("generated step (C)", "step as a CasADi Function", "qrqp (Python)", "pink (both arms)",
                 "ok-straight 10 s, C harness", "ok-straight 10 s, Python backend"):
        assert need in names, f"no row {need!r} in {names}"
    # every solver that needs nothing beyond casadi ran and answered (a build that fails is a row
    # that says "did not work": it must not pass unseen)
    for row in printed["rows"]:
        if row["name"].startswith(("qrqp", "generated step", "step as")):
            assert row["median_ns"] is not None and row["wrong"] == 0, row
    # the carry's paths counted per evaluation (None without valgrind): a 900-segment recording
    # looks its segment up, so it costs at most twice the 3-segment waypoint path (instruction
    # counts are repeatable; before the lookup it cost 97 times as much)
    counted = printed["instructions_per_call"]
    waypoints, recording = (counted[k] for k in ("path carry (waypoints, 3 segments)",
                                                 "path carry-csv (csv, 900 segments)"))
    if waypoints is not None:
        assert 0 < recording <= 2 * waypoints, (recording, waypoints)
