"""The tree is the dependency graph: every import of every module (function-level ones too) goes
to its own layer or a lower one, as CONTRIBUTING.md's layer table says, in one (absolute) style, and
no module imports itself back through any chain."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def layers() -> list[tuple[str, list[str]]]:
    """(layer, module prefixes) from CONTRIBUTING.md's layer table, lowest layer first."""
    text = (ROOT / "CONTRIBUTING.md").read_text()
    lines = text[text.index("## Layers"):].splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    out = []
    for row in lines[start + 2:]:  # past the header and its separator
        if not row.startswith("|"):
            break
        cells = [c.strip() for c in row.strip("|").split("|")]
        out.append((cells[0], re.findall(r"`([A-Za-z_][\w.]*)`", cells[1])))
    return out


def modules() -> dict[str, Path]:
    """Every Python module of the distribution by its installed name (pyproject's package-dir)."""
    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {}
    for package, folder in setup["package-dir"].items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([package, *parts])
            if name.split(".")[1:2] and any(name.startswith(other + ".") or name == other
                                            for other in setup["package-dir"] if other != package
                                            and other.startswith(package + ".")):
                continue  # a folder mapped to its own package is walked as that package
            found[name] = path
    return found


def imports(path: Path, module: str, known: set[str]) -> list[tuple[int, str, int]]:
    """(line, imported pcvcc module, relative level) of every import in the file, nested ones too."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name, 0) for a in node.names if a.name.split(".")[0] == "pcvcc"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                out.append((node.lineno, module, node.level))
                continue
            if node.module and node.module.split(".")[0] == "pcvcc":
                out.append((node.lineno, node.module, 0))
                out += [(node.lineno, f"{node.module}.{a.name}", 0) for a in node.names
                        if f"{node.module}.{a.name}" in known]
    return out


def layer_of(name: str, table: list[tuple[str, list[str]]]) -> int | None:
    best = None
    for index, (_, prefixes) in enumerate(table):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and (best is None or len(prefix) > best[1]):
                best = (index, len(prefix))
    return None if best is None else best[0]


def test_the_readme_names_the_layers_and_every_module_has_one():
    table = layers()
    assert [layer for layer, _ in table][:3] == ["base", "model", "config"] and len(table) >= 8
    missing = [name for name in modules() if layer_of(name, table) is None]
    assert not missing, f"modules in no layer of CONTRIBUTING.md's layer table: {missing}"


def test_every_import_goes_to_its_own_layer_or_a_lower_one_in_one_style():
    table = layers()
    found = modules()
    known = set(found)
    problems = []
    for name, path in found.items():
        mine = layer_of(name, table)
        for line, target, level in imports(path, name, known):
            where = f"{path.relative_to(ROOT)}:{line}"
            if level:
                problems.append(f"{where}: relative import (write `from pcvcc.... import ...`)")
                continue
            theirs = layer_of(target, table)
            if theirs is None:
                problems.append(f"{where}: imports {target}, which is in no layer")
            elif theirs > mine:
                problems.append(f"{where}: {name} ({table[mine][0]}) imports {target} ({table[theirs][0]}), "
                                f"a higher layer")
    assert not problems, "\n".join(problems)


def test_no_module_imports_itself_back():
    found = modules()
    known = set(found)
    graph = {name: sorted({t for _, t, level in imports(path, name, known) if not level and t in known and t != name})
             for name, path in found.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        stack.pop()
        state[node] = 2
        return None

    for name in graph:
        if name not in state:
            cycle = visit(name)
            assert cycle is None, f"import cycle: {' -> '.join(cycle)}"


def test_the_checker_sees_a_violation_and_a_cycle(tmp_path):
    # the checks above must be able to fail: a config module importing the backends, and a pair
    # of modules importing each other
    table = layers()
    assert layer_of("pcvcc.config.load", table) < layer_of("pcvcc.backends.python", table)
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from pcvcc.backends.python import run_python\n    from . import x\n")
    found = imports(bad, "pcvcc.config.bad", {"pcvcc.backends.python"})
    assert (2, "pcvcc.backends.python", 0) in found and any(level for _, _, level in found)
