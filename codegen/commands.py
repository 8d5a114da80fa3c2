"""The bodies of `pcvcc generate` and `pcvcc build` (the CLI parses, these do the work)."""

from __future__ import annotations

import sys
from pathlib import Path

from ..config import load_config
from .build import build, default_build_dir
from .generate import default_generated_root, generate, stale_files


def generate_command(config_source: str, out: Path | None, check: bool) -> int:
    """Generate (or with `check`, verify) a config's C.

    Args:
        config_source: the config, as for load_config.
        out: folder of model folders (default: generated/ for the shipped default config,
            build/generated/ for any other).
        check: regenerate into a temporary folder and compare instead of writing.

    Returns:
        The exit status: 0, or 1 when `check` finds stale files (listed on stderr).
    """
    config = load_config(config_source)
    root = Path(out) if out is not None else default_generated_root(config)
    if check:
        stale = stale_files(config, root)
        if stale:
            print(f"pcvcc generate --check: {root / config.name} is stale; run `pcvcc generate` and "
                  f"commit:\n  " + "\n  ".join(stale), file=sys.stderr)
            return 1
        print(f"{root / config.name}: up to date")
        return 0
    report = generate(config, root)
    print(report.text())
    return 0


def build_command(config_source: str) -> int:
    """Build the harness and shared library of a config generated at its default place."""
    config = load_config(config_source)
    gen_dir = default_generated_root(config) / config.name
    result = build(gen_dir, default_build_dir(config.name), name=config.name)
    state = "rebuilt" if result.rebuilt else "up to date"
    print(f"{result.harness}\n{result.library}\n({state}, from {gen_dir})")
    return 0
