"""pcvcc on microcontrollers: the generated step built for Cortex-M targets (pcvcc.codegen.cross),
run in QEMU on recorded states and closed loop, compared with the host, and reported (`pcvcc mcu`)."""
