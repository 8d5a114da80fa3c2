"""The backends (layer "backends"): a task run closed loop by the CasADi step in Python
(`python`), by the generated C in the firmware harness (`c`), by the FMU under fmpy (`fmu`),
and the continuous-time reference (`reference`); `setup` resolves a task for any of them."""
