"""Installed as pcvcc.codegen: the controller, plant, measurement and paths of one config as C
(generate), the firmware harness and a shared library built from it (build), that library loaded
from Python (load), and the FMU export (fmu, fmu_xml). The steps are separate; the CLI chains them.

Modules: `functions` (the CasADi Functions to generate, by role), `emit` (CasADi's C, normalised
and checked), `header` (the generated config header), `generate`, `build`, `load`, `fmu_xml`,
`fmu`, `commands` (the bodies of the CLI's generate, build and fmu)."""
