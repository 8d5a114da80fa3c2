"""The bodies of `pcvcc generate`, `pcvcc build` and `pcvcc fmu` (the CLI parses, these do the work)."""

from __future__ import annotations

import sys
from pathlib import Path

from pcvcc.codegen.build import build, default_build_dir
from pcvcc.codegen.generate import default_generated_root, fixed_geometry_config, generate, stale_files
from pcvcc.config import load_config
from pcvcc.locations import work_root


def _generated_root(config, fixed_geometry: bool) -> Path:
    """Where a config's C goes by default: generated/ or build/generated/ (default_generated_root);
    a fixed-geometry build's always build/generated/ (one robot's firmware, not committed)."""
    return work_root() / "build" / "generated" if fixed_geometry else default_generated_root(config)


def generate_command(config_source: str, out: Path | None, check: bool, *, fixed_geometry: bool = False) -> int:
    """Generate (or with `check`, verify) a config's C.

    Args:
        config_source: the config, as for load_config.
        out: folder of model folders (default: generated/ for the shipped default config,
            build/generated/ for any other and for a fixed-geometry build).
        check: regenerate into a temporary folder and compare instead of writing.
        fixed_geometry: the fixed-geometry firmware build, model <name>_fixed (never committed:
            it is one robot's build, the committed generated/ is the generic step).

    Returns:
        The exit status: 0, or 1 when `check` finds stale files (listed on stderr).
    """
    config = load_config(config_source)
    root = Path(out) if out is not None else _generated_root(config, fixed_geometry)
    if check:
        stale = stale_files(config, root, fixed_geometry=fixed_geometry)
        name = fixed_geometry_config(config).name if fixed_geometry else config.name
        if stale:
            again = "`pcvcc generate --fixed-geometry`" if fixed_geometry else "`pcvcc generate` and commit"
            print(f"pcvcc generate --check: {root / name} is stale; run {again}:\n  " + "\n  ".join(stale),
                  file=sys.stderr)
            return 1
        print(f"{root / name}: up to date")
        return 0
    report = generate(config, root, fixed_geometry=fixed_geometry)
    print(report.text())
    return 0


def _generated(config, fixed_geometry: bool = False) -> Path:
    """Generate `config`'s C at its default place if anything changed; its folder (a
    fixed-geometry build's: build/generated/<name>_fixed/)."""
    report = generate(config, _generated_root(config, fixed_geometry), fixed_geometry=fixed_geometry)
    if report.written:
        print(f"regenerated {', '.join(report.written)} in {report.out_dir}", file=sys.stderr)
    return report.out_dir


def build_command(config_source: str, *, fixed_geometry: bool = False) -> int:
    """Generate (if anything changed) and build the harness and shared library of a config (or
    of its fixed-geometry model)."""
    config = load_config(config_source)
    gen_dir = _generated(config, fixed_geometry)
    result = build(gen_dir, default_build_dir(gen_dir.name), name=gen_dir.name)
    state = "rebuilt" if result.rebuilt else "up to date"
    print(f"{result.harness}\n{result.library}\n({state}, from {gen_dir})")
    return 0


def fmu_command(config_source: str, out: Path | None, fmi: int = 2) -> int:
    """Generate a config's C (if it changed) and export it as an FMU.

    Args:
        config_source: the config, as for load_config.
        out: the .fmu to write (default: build/fmu/<name>.fmu, FMI 3.0 <name>-fmi3.fmu).
        fmi: the FMI version, 2 or 3.
    """
    from pcvcc.codegen.fmu_export import export_fmu

    config = load_config(config_source)
    gen_dir = _generated(config)
    result = export_fmu(gen_dir, out, name=config.name, fmi=fmi)
    state = "written" if result.rebuilt else "up to date"
    print(f"{result.path}\n{result.model_identifier} {result.guid} (FMI {fmi}.0, {state}, from {gen_dir})")
    return 0


def cross_build_command(config_source: str, target: str, *, fixed_geometry: bool = False) -> int:
    """Generate a config at a Cortex-M target's precision and build its MCU programs, checked
    (with `fixed_geometry`, its fixed-geometry step's)."""
    from pcvcc.codegen.cross import cross_build

    result = cross_build(load_config(config_source), target, fixed_geometry=fixed_geometry)
    state = "rebuilt" if result.rebuilt else "up to date"
    for name, path in result.programs.items():
        print(f"{name:12s} {path}")
    print(f"{result.step}: {result.step_text_bytes} bytes of code, {result.step_stack_bytes} bytes of stack "
          f"(-fstack-usage); model {result.name} ({result.target.precision}, {state}, from {result.gen_dir})")
    for check in result.checks:
        print(f"checked: {check}")
    return 0
