"""Running an MCU program in QEMU, and its clock as instructions.

QEMU 7.2 as Debian ships it has no TCG plugins, so instructions are counted by the guest's own
clock under QEMU's deterministic instruction counting: with `-icount shift=7` every guest
instruction advances the virtual clock by 2^7 = 128 ns, and SysTick, clocked by the mps2
boards' 25 MHz core clock, ticks every 40 ns: 3.2 ticks per instruction. The program reads
SysTick just before and after the call (firmware_sim/mcu/mcu_board_qemu.c); the ticks of an empty
measurement (the two reads) are subtracted, and the rest divided by 3.2 and rounded: the number
of instructions the call retired, to +-1 (the phase of the tick against the instruction). It
counts instructions, not cycles: the time estimate (pcvcc.mcu.mcu_report) states its CPI.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from pcvcc.codegen.cross import Target
from pcvcc.errors import BuildError, PcvccError

ICOUNT_SHIFT = 7
CORE_CLOCK_HZ = 25e6  # the mps2 boards' SYSCLK, which drives SysTick with CLKSOURCE = 1
TICKS_PER_INSTRUCTION = CORE_CLOCK_HZ * 2 ** ICOUNT_SHIFT * 1e-9


def qemu_command(target: Target, elf: Path, args: list[str]) -> list[str]:
    """The QEMU command line that runs `elf` on `target`'s board with `args` as its command line."""
    qemu = shutil.which("qemu-system-arm")
    if qemu is None:
        raise BuildError("qemu-system-arm not found: install the Debian package qemu-system-arm")
    for a in args:
        if " " in a:
            raise PcvccError(f"an MCU program's argument may not contain spaces: {a!r}", value=a)
    return [qemu, "-M", target.machine, "-nographic", "-monitor", "none", "-serial", "none",
            "-semihosting-config", "enable=on,target=native", "-icount", f"shift={ICOUNT_SHIFT},sleep=off",
            "-kernel", str(elf), "-append", " ".join(args)]


def run_program(target: Target, elf: Path, args: list[str], *, timeout: float = 600.0) -> str:
    """Run an MCU program in QEMU; its console output.

    Raises:
        PcvccError: QEMU failed, the program exited non-zero (its message shown) or ran too long.
    """
    cmd = qemu_command(target, elf, args)
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired as exc:
        raise PcvccError(f"{elf.name} on {target.machine} did not finish in {timeout:g} s", value=str(elf)) from exc
    if done.returncode != 0:
        raise PcvccError(f"{elf.name} on {target.machine} exited with status {done.returncode}: "
                         f"{(done.stdout + done.stderr).strip()[-1000:]}", value=" ".join(cmd))
    return done.stdout


def run_host(program: Path, args: list[str], *, timeout: float = 600.0) -> int:
    """Run the host twin of an MCU program; its exit status (mcu_steps: 4 = libm misses)."""
    done = subprocess.run([str(program), *args], capture_output=True, text=True, timeout=timeout, check=False)
    if done.returncode not in (0, 4):
        raise PcvccError(f"{program.name} exited with status {done.returncode}: {(done.stdout + done.stderr)[-1000:]}",
                         value=str(program))
    return done.returncode


def instructions(ticks: np.ndarray, overhead_ticks: int) -> np.ndarray:
    """Instructions of each measured call from its SysTick ticks (see the module docstring)."""
    return np.rint((np.asarray(ticks, dtype=float) - overhead_ticks) / TICKS_PER_INSTRUCTION).astype(np.int64)
