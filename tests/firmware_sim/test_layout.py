"""firmware_sim/ by product: one folder per product, each saying what it holds, and no file name
twice across them (the host build puts its objects in one folder, the FMU its sources/ side by
side, and every build includes headers by bare name)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIRMWARE = ROOT / "firmware_sim"
PRODUCTS = ("runtime", "world", "host", "harness", "fmu", "plant_fmu", "mcu", "bench")
# Each FMU names its model to the one FMI runtime (fmu/fmu2.c, fmu3.c, fmu_common.c) through a header
# of this name in its own folder (Reference-FMUs' config.h): an FMU's sources/ holds one model's,
# so the two never meet in one folder, and the wrappers include the model they are built with.
PER_MODEL = {"fmu_core.h": ("fmu", "plant_fmu")}


def _files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.is_file())


def test_the_top_holds_only_the_build_and_each_product_folder_says_what_it_is():
    assert sorted(p.name for p in _files(FIRMWARE)) == ["Makefile", "__init__.py", "flags.mk"]
    folders = sorted(p.name for p in FIRMWARE.iterdir() if p.is_dir() and p.name != "__pycache__")
    assert folders == sorted(PRODUCTS)
    for product in PRODUCTS:
        readme = (FIRMWARE / product / "README.md").read_text()
        assert readme.startswith(f"# {product}/"), product
        assert 3 <= len(readme.strip().splitlines()) <= 7, product
        # the README names every C file of its folder
        for path in _files(FIRMWARE / product):
            if path.suffix in (".c", ".h", ".ld"):
                stem = path.stem.split("_")[0] if path.stem.startswith("mcu_") else path.stem
                assert stem in readme, (product, path.name)


def test_no_file_name_twice_across_the_products():
    names = Counter(p.name for product in PRODUCTS for p in _files(FIRMWARE / product) if p.name != "README.md")
    assert [n for n, k in names.items() if k > 1 and n not in PER_MODEL] == []
    for name, owners in PER_MODEL.items():
        assert sorted(pr for pr in PRODUCTS if (FIRMWARE / pr / name).is_file()) == sorted(owners), name
    assert names["pcvcc_runtime.h"] == 1 and names["fmu3.c"] == 1
