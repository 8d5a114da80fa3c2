"""The README's and the manual's (docs/*.md) Python blocks run as they are shown, the pages hold
what a reader follows (links, paths), and the manual builds as a site with no warning.

- Every ```python block of README.md and docs/*.md runs, from the checkout root, with the venv's
  Python. A block that reads a run's results (`results/sim/ok-straight-pcvcc-c/`) gets them from
  one run of the demo's command first (its C build is the checkout's, cached like `make demo`'s).
- `mkdocs build --strict` (the `docs` extra, which `make test` installs) builds the site.
- The shell lines: tests/test_doc_shell.py.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from doc_blocks import PAGES, ROOT, VENV_BIN, blocks

DEMO_RESULTS = "results/sim/ok-straight-pcvcc-c/"


@pytest.fixture(scope="module")
def demo_results():
    """The results folder of `make demo`'s run (its command, without the figures)."""
    done = subprocess.run([str(VENV_BIN / "pcvcc"), "run", "ok-straight", "--backend", "c", "--no-plots"],
                          cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    assert (ROOT / DEMO_RESULTS / "log.npz").is_file()


# What a block's output must show besides its exit status 0 and some output, for the blocks that
# contain the string (the figures the page quotes).
def _max_err(stdout: str, label: str) -> float:
    lines = dict(line.split(":", 1) for line in stdout.splitlines() if ":" in line)
    return float(lines[label])


CHECKS = {
    "run_python(setup": lambda out: "fault" in out and _max_err(out, "max |r_p - r| [m]") < 3e-6,
    "read_columns(": lambda out: re.search(r"^10001 periods, max track_err (\S+)", out, re.M) is not None
    and float(re.search(r"max track_err (\S+)", out).group(1)) < 3e-6,
}


@pytest.mark.parametrize("name,block", blocks("python"), ids=[n for n, _ in blocks("python")])
def test_every_python_block_runs_as_shown_from_the_checkout_root(name, block, request):
    if DEMO_RESULTS in block:
        request.getfixturevalue("demo_results")
    done = subprocess.run([sys.executable, "-c", block], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"{name}:\n{done.stderr}"
    assert done.stdout.strip(), f"{name} printed nothing: a block shows what it computes"
    checks = [check for marker, check in CHECKS.items() if marker in block]
    assert all(check(done.stdout) for check in checks), f"{name} printed:\n{done.stdout}"


def test_the_firmware_block_uses_only_what_the_firmware_header_and_the_runtime_declare():
    page = (ROOT / "docs" / "your-firmware.md").read_text()
    block = re.search(r"```c\n(.*?)```", page, re.S).group(1)
    runtime = next(ROOT.glob("firmware_sim/**/pcvcc_runtime.h")).read_text()
    interface = (ROOT / "generated" / "sim" / "sim_interface.h").read_text()
    names = set(re.findall(r"\b(pcvcc_\w+|PCVCC_\w+)\b", block))
    assert len(names) > 5
    assert [name for name in names if name not in runtime and name not in interface] == []


def test_the_readme_is_a_landing_page_that_links_into_the_docs():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    links = re.findall(r"\]\((docs/[\w./-]+?\.md)(?:#[\w-]+)?\)", text)
    assert {Path(link).name for link in links} >= {"install.md", "your-arm.md", "theory.md", "results.md"}
    assert [link for link in links if not (ROOT / link).is_file()] == []


def test_the_docs_build_with_mkdocs_strict_and_hold_every_page_the_reference_and_the_maths(tmp_path):
    try:
        import mkdocs  # noqa: F401
        import mkdocstrings  # noqa: F401
    except ImportError as missing:
        pytest.fail(f"the docs extra is not installed ({missing}): pip install -e '.[docs]' (make test does)")
    site = tmp_path / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "WARNING" not in done.stderr, done.stderr
    for page in sorted((ROOT / "docs").glob("*.md")):
        html = site / ("index.html" if page.stem == "index" else f"{page.stem}/index.html")
        assert html.is_file(), page.name
    for package in ("config", "controller", "backends", "runs", "codegen", "model"):
        html = (site / "reference" / package / "index.html").read_text()
        assert f"pcvcc.{package}" in html and html.count("doc-heading") > 3, package
    theory = (site / "theory" / "index.html").read_text()
    assert theory.count('class="arithmatex"') > 10
    # the maths need no network when read: every script is the site's own, MathJax and its fonts too
    scripts = re.findall(r'<script[^>]* src="([^"]+)"', theory)
    assert "../javascripts/mathjax/tex-mml-chtml.js" in scripts and not [s for s in scripts if "//" in s], scripts
    assert all((site / "theory" / src).resolve().is_file() for src in scripts), scripts
    assert list((site / "javascripts" / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2").glob("*.woff"))
    for figure in sorted((ROOT / "docs").glob("*.png")):
        assert (site / figure.name).is_file(), figure.name
        assert any(f'src="../{figure.name}"' in p.read_text() or f'src="{figure.name}"' in p.read_text()
                   for p in site.rglob("index.html")), f"{figure.name} is not shown on any page"


def test_every_file_of_the_checkout_the_pages_name_exists():
    """A path in backticks that starts at a folder of the checkout (`firmware_sim/runtime/...`,
    `pcvcc/controller/step.py`) names a file or folder that is there: a renamed module or a moved
    C file shows here, not in a reader's shell. `{h,c}` stands for both files."""
    tops = {p.name for p in ROOT.iterdir() if p.is_dir() and not p.name.startswith(".")} - {"build", "results"}
    missing = []
    for page in PAGES:
        for token in re.findall(r"`([\w.-]+(?:/[\w.{},-]+)+)/?`", page.read_text()):
            if token.split("/", 1)[0] not in tops or "<" in token:
                continue
            alternatives = re.fullmatch(r"(.*)\{([\w,]+)\}(.*)", token)
            paths = ([alternatives[1] + part + alternatives[3] for part in alternatives[2].split(",")]
                     if alternatives else [token])
            missing += [f"{page.name}: {path}" for path in paths if not (ROOT / path).exists()]
    assert missing == []
