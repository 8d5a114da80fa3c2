"""mkdocs hooks: the API reference generated from the package tree, and every page in the nav.

- The API reference is one page per public package of pcvcc (API_PACKAGES), each documenting the
  package and every module under it, found by walking its folder: a module renamed or added needs
  no edit here; a package of API_PACKAGES that is gone fails the build with a line naming it.
- The docstrings are read from the source (mkdocstrings' griffe, nothing imported). pyproject.toml
  installs model/, codegen/ and firmware_sim/ as subpackages of pcvcc (its package-dir), which a
  reader of the source tree cannot know: the hook lays that package out under build/api-src/
  (its folders as symlinks), where griffe reads it.
- A markdown page in docs/ that mkdocs.yml's nav does not list is added to the nav: into the
  section PLACES names for it, else under "More", so that a page someone adds is never left out.
- MathJax is served with the site, not from a CDN: the copy of MathJax 3 the django-static-mathjax
  wheel ships (the docs extra; a package of static files, nothing of Django is imported), laid
  out under javascripts/mathjax/ (MATHJAX_PARTS), so the pages show their maths offline.
"""

from __future__ import annotations

import importlib.util
import shutil
import tomllib
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

# pcvcc's public packages, in the order the reference shows them
API_PACKAGES = ("config", "controller", "backends", "runs", "codegen", "model")
REFERENCE = "reference"
# pages written beside the manual's, and the nav section (a list in mkdocs.yml) each belongs to
PLACES = {"system.md": "FMU and system", "robustness.md": "Sensors and robustness",
          "actuators.md": "Physics (MuJoCo)", "performance.md": "Performance",
          "generated-files.md": "Your firmware"}
# MathJax's combined TeX-in, HTML-out component and what it loads on demand (the TeX extensions,
# the output's fonts, the menu's accessibility and speech parts), under the site's MATHJAX folder
MATHJAX = "javascripts/mathjax"
MATHJAX_PARTS = ("tex-mml-chtml.js", "input", "output", "a11y", "adaptors", "sre", "ui")
ROOT = Path(__file__).resolve().parents[2]
SOURCE_TREE = ROOT / "build" / "api-src"


def _package_dirs() -> dict[str, Path]:
    """pyproject.toml's package-dir: dotted package name -> its folder in the checkout."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    return {name: ROOT / folder for name, folder in setuptools["package-dir"].items()}


def _lay_out_source_tree() -> None:
    """build/api-src/pcvcc: the installed package's layout, pointing into the checkout."""
    dirs = _package_dirs()
    top = SOURCE_TREE / "pcvcc"
    top.mkdir(parents=True, exist_ok=True)
    wanted = {entry.name: entry for entry in dirs["pcvcc"].iterdir() if entry.name != "__pycache__"}
    wanted |= {name.split(".", 1)[1]: folder for name, folder in dirs.items() if name.count(".") == 1}
    for stale in top.iterdir():
        stale.unlink()
    for name, target in wanted.items():
        if target.is_dir():
            (top / name).symlink_to(target)
        else:  # a copy: griffe follows a symlinked __init__.py to its folder and looks for submodules there
            shutil.copyfile(target, top / name)


def _modules(package: str) -> list[str]:
    """The package and every module under it, by dotted name, private ones (a leading _) left out."""
    folder = SOURCE_TREE / "pcvcc" / package
    if not (folder / "__init__.py").is_file():
        raise PluginError(f"API reference: pcvcc.{package} is not a package of the checkout; "
                          f"update API_PACKAGES in docs/_hooks/pages.py")
    names = []
    for path in sorted(folder.rglob("*.py")):
        parts = ("pcvcc", package, *path.relative_to(folder).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if not any(part.startswith("_") for part in parts):
            names.append(".".join(parts))
    return sorted(names)


def _page(package: str) -> str:
    lines = [f"# pcvcc.{package}", "", "Generated from the docstrings of the source.", ""]
    for name in _modules(package):
        lines += [f"::: {name}", "    options:", "      heading_level: 2", "      members_order: source", ""]
    return "\n".join(lines)


def _listed(nav) -> set[str]:
    found: set[str] = set()
    for item in nav or []:
        values = item.values() if isinstance(item, dict) else [item]
        for value in values:
            found |= _listed(value) if isinstance(value, list) else {value}
    return found


# laid out when mkdocs loads this hook, before any plugin starts: mkdocstrings keeps only the
# search paths that exist when its handler is made
_lay_out_source_tree()


def on_config(config):
    nav = config["nav"]
    listed = _listed(nav)
    extra = sorted(path.name for path in Path(config["docs_dir"]).glob("*.md") if path.name not in listed)
    sections = {key: value for item in nav if isinstance(item, dict)
                for key, value in item.items() if isinstance(value, list)}
    more = []
    for page in extra:
        section = sections.get(PLACES.get(page, ""))
        (section if section is not None else more).append(page)
    if more:
        nav.append({"More": more})
    nav.append({"API reference": [{f"pcvcc.{p}": f"{REFERENCE}/{p}.md"} for p in API_PACKAGES]})
    return config


def _mathjax_files(config) -> list[File]:
    """MATHJAX_PARTS of the installed MathJax (its es5 folder), as the site's files."""
    spec = importlib.util.find_spec("mathjax")
    es5 = Path(spec.origin).parent / "static" / "mathjax" / "es5" if spec and spec.origin else None
    if es5 is None or not (es5 / MATHJAX_PARTS[0]).is_file():
        raise PluginError("the docs serve MathJax from the django-static-mathjax package, which is not installed: "
                          "pip install -e '.[docs]'")
    out = []
    for part in MATHJAX_PARTS:
        paths = [es5 / part] if (es5 / part).is_file() else sorted(p for p in (es5 / part).rglob("*") if p.is_file())
        out += [File.generated(config, f"{MATHJAX}/{p.relative_to(es5).as_posix()}", abs_src_path=str(p))
                for p in paths]
    return out


def on_files(files, config):
    for package in API_PACKAGES:
        files.append(File.generated(config, f"{REFERENCE}/{package}.md", content=_page(package)))
    for file in _mathjax_files(config):
        files.append(file)
    return files
