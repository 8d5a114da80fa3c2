"""Installed as pcvcc.firmware_sim: the hand-written C of pcvcc (no Python here).

One folder per product, each with a README.md: runtime/ (pcvcc_runtime.{h,c}, what a firmware
links, and example_firmware.c), world/ (the simulated plant and the tasks' paths), host/ (what
the host programs share), harness/ (the fixed-rate closed loop), fmu/ (the FMU core and its FMI
2.0 / 3.0 adapters), mcu/ (the Cortex-M board programs) and bench/ (the timing programs), with
the Makefile and flags.mk that build them against one generated model at the top.
pcvcc.locations.firmware_dir() finds this folder, installed or in a checkout.
"""
