# The compile flags of every pcvcc build: the host harness and shared library (Makefile), the
# FMU's binary (codegen/fmu.py) and the Cortex-M builds (codegen/cross.py). Written once, here:
# the Makefile includes this file and pcvcc reads it (pcvcc/codegen/flags.py).
#
# -std=c99 (not gnu99) also keeps GCC from fusing a*b+c into one FMA (ISO C's default
# -ffp-contract=off): fused, the results would differ from CasADi's in the last bits.
PCVCC_WARNINGS := -std=c99 -Wall -Wextra -Werror -pedantic -Wmissing-prototypes -Wdouble-promotion -Wfloat-conversion
PCVCC_OPT := -O2
# The generated C on the Cortex-M targets (codegen/cross.py): GCC's if-conversion turns every
# branch of the step's (c?a:0), fmin and fmax into IT blocks of conditional instructions that
# are fetched either way; without it the side not taken is skipped. Measured with pcvcc mcu
# (instructions per call, median of the 201 recorded states, outputs bit-identical to -O2's):
# M7 7754 -> 7641, M4F 7851 -> 7456 (docs/performance.md). -Os on the M4F counts 7341, but by
# VMLA.F32 in place of a VMUL and a VADD: one instruction fewer, a cycle more (3 against 2), so
# it is not used. Flags change no value: -std=c99 keeps contraction off.
PCVCC_OPT_CORTEX_M7 := -O2 -fno-if-conversion -fno-if-conversion2
PCVCC_OPT_CORTEX_M4F := -O2 -fno-if-conversion -fno-if-conversion2
# CasADi's generated functions leave some parameters (iw, w, mem) unused by design.
PCVCC_GENERATED := -Wno-unused-parameter
