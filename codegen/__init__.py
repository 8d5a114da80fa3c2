"""Code generation: the controller, plant, measurement and paths of one config as C (generate),
the firmware harness and a shared library built from it (build), and that library loaded from
Python (load). The three are separate steps that the CLI chains."""

from .generate import GenerateReport, default_generated_root, generate, stale_files

__all__ = ["GenerateReport", "default_generated_root", "generate", "stale_files"]
