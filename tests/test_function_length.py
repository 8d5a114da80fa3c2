"""Functions a reader takes in at once: none in pcvcc/, codegen/ or model/ longer than
MAX_LINES (CONTRIBUTING.md, "How long a function grows"). Counted from its `def` line to its
last line, docstring and comments included, nested functions inside their parent's count."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

from pcvcc.codegen import generate

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = ("pcvcc", "codegen", "model")
MAX_LINES = 80


def function_lengths() -> dict[str, int]:
    """Every function's length in lines, by "<file>:<line> <name>"."""
    out = {}
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    out[f"{path.relative_to(ROOT)}:{node.lineno} {node.name}"] = node.end_lineno - node.lineno + 1
    return out


def test_the_counter_reads_every_folder_and_counts_a_function_as_inspect_does():
    lengths = function_lengths()
    assert {k.split("/")[0] for k in lengths} == set(FOLDERS)
    lines, start = inspect.getsourcelines(generate.resolve)
    assert lengths[f"codegen/generate.py:{start} resolve"] == len(lines) > 10


def test_no_function_in_pcvcc_codegen_or_model_is_longer_than_80_lines():
    long = {k: v for k, v in function_lengths().items() if v > MAX_LINES}
    assert not long, "split by what they do (CONTRIBUTING.md): " + ", ".join(
        f"{k} ({v} lines)" for k, v in sorted(long.items(), key=lambda kv: -kv[1]))
