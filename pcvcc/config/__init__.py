"""The typed configuration (layer "config"): TOML files read, checked and resolved into frozen
dataclasses. Modules: `schema` (the dataclasses and their defaults), `fields` (reading fields,
collecting problems), `source` (files and `extends`), `load` (load_config), `starts` (a task's
start solved from its hand targets when the task is set up: solved_task)."""

from pcvcc.config.load import load_config
from pcvcc.config.schema import (PATH_KINDS, SOLVERS, Arm, Config, Gains, Initial, PathSpec, Platform, Target,
                                 Task)
from pcvcc.config.source import DEFAULT_CONFIG

__all__ = ["Arm", "Config", "DEFAULT_CONFIG", "Gains", "Initial", "PATH_KINDS", "PathSpec", "Platform", "SOLVERS",
           "Target", "Task", "load_config"]
