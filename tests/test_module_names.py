"""Each module of pcvcc/, codegen/ and model/ is named for what it holds, once: no two files share a
name (a reader who meets `world` or `report` in a traceback or an import knows which file it is).
Package __init__.py files are the one exception."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TREES = ("pcvcc", "codegen", "model")


def test_no_two_modules_share_a_file_name():
    where: dict[str, list[str]] = defaultdict(list)
    for tree in TREES:
        for path in (ROOT / tree).rglob("*.py"):
            if path.name != "__init__.py":
                where[path.name].append(str(path.relative_to(ROOT)))
    assert len(where) > 50  # the trees were found
    assert {name: paths for name, paths in where.items() if len(paths) > 1} == {}
