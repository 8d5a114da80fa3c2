"""The README's and the manual's shell lines run as written, in a fresh shell from the checkout.

Every ```sh block of README.md and docs/*.md runs in a new `bash -e` from the checkout: no venv
activated, no VIRTUAL_ENV, no .venv/bin on PATH, so a line that needs the venv must say so
(`source .venv/bin/activate` or `.venv/bin/pcvcc`). The lines of LONG are shown but not run, each
for the reason given; every other line runs. ```text blocks are synopses, not commands. A file a
block writes at the top of the checkout (a config) is removed after it.
"""

from __future__ import annotations

import subprocess

import pytest
from doc_blocks import ROOT, VENV_BIN, blocks, fresh_env

# Shell lines shown but not run (matched at the start of a line of a ```sh block), and why.
LONG = {
    "make test": "the test suite itself: it runs this test",
    "pcvcc run ok-straight --backend c --config panda.toml":
        "generates and compiles a new robot's C (about a minute on 2 cores); "
        "tests/test_your_own_arm.py runs this Panda config in the C backend on the session's build",
    "pcvcc run hexagon --backend c --config panda.toml": "the same Panda build as the line above",
    "pcvcc run carry-csv --config pcvcc:carry.toml --backend c":
        "generates and compiles the carry config's C (its controller and plant, some 20 s of gcc); "
        "tests/tasks/test_own_paths.py runs it",
    "pcvcc results --config pcvcc:carry.toml":
        "runs every task of the config in Python, about 2 min; tests/runs/test_output.py checks the table on short runs",
    "pip install --quiet -e '.[bench]'": "downloads the benchmark's QP solvers from the package index",
    "pcvcc bench --quick --json": "needs the bench extra of the line above; tests/bench runs the quick bench",
}


def _runnable(block: str) -> str:
    return "".join(line for line in block.splitlines(keepends=True)
                   if not any(line.lstrip().startswith(long) for long in LONG))


def test_every_long_shell_line_is_still_shown():
    shown = [line.strip() for _, block in blocks("sh") for line in block.splitlines()]
    assert [long for long in LONG if not any(line.startswith(long) for line in shown)] == []


def _shell_scripts() -> list[tuple[str, str]]:
    """(names, the block's lines less LONG's) of every ```sh block; a block shown on several pages
    (the README's and docs/install.md's quick start) runs once, under all its names."""
    scripts: dict[str, list[str]] = {}
    for name, block in blocks("sh"):
        scripts.setdefault(_runnable(block), []).append(name)
    return [(" = ".join(names), script) for script, names in scripts.items()]


@pytest.mark.parametrize("name,script", _shell_scripts(), ids=[n for n, _ in _shell_scripts()])
def test_every_quick_shell_line_runs_in_a_fresh_shell_from_the_checkout(name, script):
    if not script.strip() or all(line.lstrip().startswith("#") for line in script.splitlines() if line.strip()):
        pytest.skip(f"{name}: every line is in LONG (shown, not run)")
    before = {p for p in ROOT.iterdir() if p.is_file()}
    try:
        done = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", script], cwd=ROOT, env=fresh_env(),
                              capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL)
    finally:
        for made in {p for p in ROOT.iterdir() if p.is_file()} - before:   # a config the block wrote
            made.unlink()
    assert done.returncode == 0, f"{name} ({script!r}):\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"


def test_the_fresh_shell_has_no_venv_so_a_bare_pcvcc_line_would_fail():
    done = subprocess.run(["bash", "-c", "command -v pcvcc; echo \"$VIRTUAL_ENV\""], cwd=ROOT, env=fresh_env(),
                          capture_output=True, text=True, timeout=60)
    assert str(VENV_BIN) not in done.stdout and done.stdout.strip() == ""


