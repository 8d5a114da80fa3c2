/* mcu_board.h: what an MCU program needs from the board it runs on, so that one program runs on
 * the emulated Cortex-M boards (mcu_board_qemu.c: semihosting, SysTick, a painted stack) and on
 * the host (mcu_board_host.c: stdio), where its outputs are compared bit for bit.
 *
 * Hand-written; no model types: a program passes bytes and reads counters. */
#ifndef MCU_BOARD_H
#define MCU_BOARD_H

#include <stddef.h>

/* The program's entry point, called by the board's reset code (or the host's main). Returns the
 * exit status. */
int mcu_main(void);

/* The program's command line into buf (size bytes, terminated): the program's own file name
 * first (QEMU puts the -kernel file there), then its arguments (QEMU's -append, the host's argv),
 * separated by spaces. Returns 0, or -1 when it does not fit. */
int mcu_args(char *buf, size_t size);

/* A host file opened for reading ("rb") or writing ("wb"). Returns a handle >= 0, or -1. */
long mcu_open(const char *path, const char *mode);

/* Reads exactly n bytes. Returns 0, or -1 on a short read or an error. */
int mcu_read(long handle, void *buf, size_t n);

/* Writes n bytes. Returns 0 or -1. */
int mcu_write(long handle, const void *buf, size_t n);

void mcu_close(long handle);

/* A line of text on the console. */
void mcu_print(const char *text);

/* Ends the program with this exit status (QEMU exits with it). */
void mcu_exit(int status);

/* A free-running counter of the emulator's virtual clock, in ticks (0 on the host). */
unsigned long mcu_ticks(void);

/* Ticks of an interval from two mcu_ticks() readings, wrap-around included. */
unsigned long mcu_ticks_between(unsigned long start, unsigned long end);

/* Fills the unused stack below the caller's frame with a pattern (a no-op on the host). */
void mcu_paint_stack(void);

/* Bytes of stack written since mcu_paint_stack below the level it was called at (0 on the host). */
size_t mcu_stack_used(void);

#endif /* MCU_BOARD_H */
