# The compile flags of every pcvcc build: the host harness and shared library (Makefile), the
# FMU's binary (codegen/fmu.py) and the Cortex-M builds (codegen/cross.py). Written once, here:
# the Makefile includes this file and pcvcc reads it (pcvcc/codegen/flags.py).
#
# -std=c99 (not gnu99) also keeps GCC from fusing a*b+c into one FMA (ISO C's default
# -ffp-contract=off): fused, the results would differ from CasADi's in the last bits.
PCVCC_WARNINGS := -std=c99 -Wall -Wextra -Werror -pedantic -Wmissing-prototypes -Wdouble-promotion -Wfloat-conversion
PCVCC_OPT := -O2
# CasADi's generated functions leave some parameters (iw, w, mem) unused by design.
PCVCC_GENERATED := -Wno-unused-parameter
