"""Installed as pcvcc.firmware_sim: the hand-written C of pcvcc (no Python here).

The runtime (pcvcc_runtime.{h,c}: the controller step's wiring; pcvcc_world.{h,c}: the simulated
plant around it), the host tools (pcvcc_host.{h,c}), the fixed-rate harness, the FMU wrapper and
the benchmark programs, with the Makefile that builds them against one generated model.
pcvcc.locations.firmware_dir() finds this folder, installed or in a checkout.
"""
