"""Any URDF, however broken, gives one line naming the file and what is wrong (exit 2 from the
command line), never a traceback; a frame name shared by a link and a joint takes the link.

The fuzz (tests/model/urdf_mutations.py): the shipped Sawyer and UR5 URDFs with a tag or
attribute removed, limits NaN, infinite, inverted or not numbers, names used twice, loops, a
chain without a moving joint, broken XML, and seeded random edits.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pcvcc.config import load_config
from pcvcc.errors import PcvccError
from pcvcc.model.urdf import Arm, arm_model, inspect_arm

from urdf_mutations import mutations

_URDF = Path(__file__).resolve().parents[2] / "model" / "urdf"
_SOURCES = (("sawyer6.urdf", "hand"), ("ur5.urdf", "tool0"))


def _cases():
    for name, frame in _SOURCES:
        for k, (what, text, fr) in enumerate(mutations((_URDF / name).read_text(), frame, n_random=40)):
            yield f"{name}-{k}", what, text, fr


CASES = list(_cases())


def _sane(info) -> bool:
    return (info.nq >= 1 and np.all(info.lower <= info.upper) and not np.any(np.isnan(info.velocity))
            and np.all(info.velocity >= 0))


def test_every_mutated_urdf_is_refused_in_one_line_or_gives_a_sane_arm(tmp_path, capfd):
    tracebacks, refused, loaded = [], 0, 0
    for key, what, text, frame in CASES:
        path = tmp_path / f"{key}.urdf"
        path.write_text(text)
        try:
            info = inspect_arm(Arm(path, frame))
        except PcvccError as exc:
            refused += 1
            assert str(path) in str(exc) and "\n" not in str(exc), (what, str(exc))
        except Exception as exc:   # noqa: BLE001 - the point of the test
            tracebacks.append(f"{what}: {type(exc).__name__}: {exc}")
        else:
            loaded += 1
            model = arm_model(Arm(path, frame)).model
            data = model.createData()
            pin.framesForwardKinematics(model, data, np.zeros(model.nq))
            assert _sane(info) and all(np.all(np.isfinite(d.translation)) for d in data.oMf), what
    assert tracebacks == [], tracebacks
    assert refused > 100 and loaded > 20, (refused, loaded)   # the fuzz exercised both outcomes
    # whatever the parser said on the way is inside those lines or one "pcvcc: note:" line each
    err = capfd.readouterr().err
    assert all(ln.startswith("pcvcc: note: URDF ") for ln in err.splitlines()), err


def _config_for(tmp_path: Path, urdf: Path, frame: str, extra: str = "") -> Path:
    path = tmp_path / f"{urdf.stem}.toml"
    path.write_text(f'name = "fuzz"\nextends = "pcvcc:sim.toml"\n'
                    f'arms.left = {{ urdf = "{urdf}", frame = "{frame}"{extra} }}\n'
                    f'arms.right = {{ urdf = "{urdf}", frame = "{frame}"{extra} }}\n')
    return path


@pytest.mark.parametrize("key, what, text, frame", [c for c in CASES if c[0].startswith("sawyer6")][:40:3],
                         ids=lambda v: v if isinstance(v, str) and len(v) < 60 and "\n" not in v else "")
def test_a_config_with_a_mutated_urdf_loads_or_is_one_line_naming_the_arm(tmp_path, key, what, text, frame):
    urdf = tmp_path / f"{key}.urdf"
    urdf.write_text(text)
    try:
        load_config(_config_for(tmp_path, urdf, frame))
    except PcvccError as exc:
        first = str(exc).splitlines()[0]
        assert "arms.left" in first or "invalid config" in first, (what, str(exc))


@pytest.mark.parametrize("what", ["a loop: the first joint hangs from the tip", "an rpy of two numbers",
                                  "j0 limits inverted", "truncated XML"])
def test_the_command_line_says_it_in_one_line_and_exits_2(tmp_path, what):
    key, _, text, frame = next(c for c in CASES if c[1] == what and c[0].startswith("sawyer6"))
    urdf = tmp_path / f"{key}.urdf"
    urdf.write_text(text)
    done = subprocess.run([sys.executable, "-m", "pcvcc", "run", "ok-straight", "--config",
                           str(_config_for(tmp_path, urdf, frame))], capture_output=True, text=True)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("pcvcc: error: ") and str(urdf) in lines[0], done.stderr


def _shared_name_urdf(tmp_path: Path) -> Path:
    """The Sawyer with the joint that carries the 'hand' link also named 'hand'."""
    path = tmp_path / "sawyer_shared.urdf"
    path.write_text((_URDF / "sawyer6.urdf").read_text().replace('name="hand_joint"', 'name="hand"'))
    return path


def test_a_frame_name_shared_by_a_link_and_a_joint_takes_the_link_or_the_named_kind(tmp_path):
    urdf = _shared_name_urdf(tmp_path)
    plain = arm_model(Arm((_URDF / "sawyer6.urdf"), "hand"))
    link = arm_model(Arm(urdf, "hand"))
    joint = arm_model(Arm(urdf, "hand", frame_type="joint"))
    assert link.model.frames[link.frame_id].type == pin.FrameType.BODY
    assert joint.model.frames[joint.frame_id].type == pin.FrameType.FIXED_JOINT
    theta = np.linspace(-0.5, 0.5, plain.info.nq)
    points = []
    for chain in (plain, link, joint):
        data = chain.model.createData()
        pin.framesForwardKinematics(chain.model, data, theta)
        points.append(data.oMf[chain.frame_id].translation)
    # the link's frame is the original's; the joint that carries it sits at the same place
    assert np.array_equal(points[0], points[1]) and np.allclose(points[0], points[2], rtol=0, atol=1e-12)
    with pytest.raises(PcvccError, match=r"frame 'j3' in .* is not a link \(it is: joint\)"):
        arm_model(Arm(urdf, "j3", frame_type="link"))
    config = load_config(_config_for(tmp_path, urdf, "hand", ', frame_type = "link"'))
    assert config.left.frame_type == "link" and config.m == 6
    with pytest.raises(PcvccError, match=r"arms.left.frame_type: got 'tool' \(allowed: link, joint\)"):
        load_config(_config_for(tmp_path, urdf, "hand", ', frame_type = "tool"'))


def test_a_link_and_a_joint_of_one_name_and_the_hand_another_link_runs_ok_straight(tmp_path, capsys):
    """Pinocchio's reduction looked the shared name up without a frame type ("Several frames
    match the filter"): the robot could not run at all, whichever frame was the hand."""
    urdf = tmp_path / "sawyer_l3.urdf"
    urdf.write_text((_URDF / "sawyer6.urdf").read_text().replace('name="j3"', 'name="l3"'))   # link l3 exists
    chain = arm_model(Arm(urdf, "hand"))
    kinds = sorted(str(f.type).rsplit(".", 1)[-1] for f in chain.model.frames if f.name == "l3")
    assert kinds == ["BODY", "JOINT"] and chain.info.joint_names[3] == "l3"
    plain = arm_model(Arm(_URDF / "sawyer6.urdf", "hand"))
    theta = np.linspace(-0.5, 0.5, plain.info.nq)
    points = []
    for c in (plain, chain):
        data = c.model.createData()
        pin.framesForwardKinematics(c.model, data, theta)
        points.append(data.oMf[c.frame_id].translation.copy())
    assert np.array_equal(points[0], points[1])   # the same arm: only a name changed
    from pcvcc.cli import main

    code = main(["run", "ok-straight", "--config", str(_config_for(tmp_path, urdf, "hand")), "--json", "--no-plots",
                 "--out", str(tmp_path / "results")])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["final_fault"] == 0 and summary["max_track_err"] < 1e-5
