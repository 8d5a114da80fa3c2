"""The code blocks of README.md and the manual (docs/*.md), for tests/test_readme.py (the Python
blocks, the site) and tests/test_doc_shell.py (the shell lines)."""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
VENV_BIN = Path(sys.executable).parent

_FENCE = re.compile(r"^(?P<indent> *)```(?P<lang>[\w-]*)\n(?P<body>.*?)^(?P=indent)```", re.M | re.S)


def blocks(lang: str) -> list[tuple[str, str]]:
    """(page:n, text) of every fenced block of that language, dedented, in page order."""
    out = []
    for page in PAGES:
        text = page.read_text()
        found = [m for m in _FENCE.finditer(text) if m.group("lang") == lang]
        for n, m in enumerate(found, 1):
            indent = len(m.group("indent"))
            body = "".join(line[indent:] for line in m.group("body").splitlines(keepends=True))
            out.append((f"{page.relative_to(ROOT)}:{lang}{n}", body))
    return out


def fresh_env() -> dict[str, str]:
    """The environment of a new shell that has not activated the venv."""
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME")}
    keep = [p for p in env.get("PATH", "").split(os.pathsep) if p and Path(p).resolve() != VENV_BIN.resolve()]
    env["PATH"] = os.pathsep.join(keep)
    return env
