/* mcu_board_qemu.c: mcu_board.h on QEMU's mps2 boards (AN500: Cortex-M7, AN386: Cortex-M4F),
 * with the vector table and reset code (CMSIS-style, tiny, in C).
 *
 * Console and files are ARM semihosting (BKPT 0xAB; QEMU's -semihosting-config enable=on,
 * target=native serves them from the host). The clock is SysTick, run from the core clock
 * (25 MHz on these boards: one tick per 40 ns of virtual time) as a 24-bit down-counter. Run
 * with `-icount shift=7`, QEMU advances virtual time by 2^7 = 128 ns per guest instruction, so
 * an interval of n instructions lasts 3.2 n ticks: pcvcc.mcu divides by 3.2 and rounds, which
 * is exact to +-1 instruction (the timer read itself included, measured and subtracted there).
 * The counter wraps after 2^24 ticks, 5.2 million instructions: far above one step.
 *
 * The stack is painted with a word pattern below the caller's frame; the lowest word no longer
 * holding it shows how deep a call went, counted from the painter's stack pointer (the margin
 * left unpainted below it counts as used: at most 64 B too many; the painter's own few bytes of
 * frame, below the caller's, are the only ones it can miss). */
#include <stdint.h>
#include <string.h>

#include "mcu_board.h"

/* Linker-script symbols (mcu_cortexm.ld). */
extern uint32_t __data_load[], __data_start[], __data_end[], __bss_start[], __bss_end[];
extern uint32_t __stack_limit[], __stack_top[];

#define SYS_OPEN 0x01
#define SYS_CLOSE 0x02
#define SYS_WRITE0 0x04
#define SYS_WRITE 0x05
#define SYS_READ 0x06
#define SYS_GET_CMDLINE 0x15
#define SYS_EXIT_EXTENDED 0x20
#define ADP_STOPPED_APPLICATION_EXIT 0x20026

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u)
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_MASK 0xFFFFFFu
#define PAINT 0xC5A5C5A5u
#define PAINT_MARGIN_WORDS 16 /* left unpainted below the painter's own frame */

static uint32_t *counted_from; /* the painter's stack pointer: where the caller's calls start */
static uint32_t *painted_from; /* the first word below the margin */

static long semihost(long op, void *arg) {
  register long r0 __asm__("r0") = op;
  register void *r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

int mcu_args(char *buf, size_t size) {
  uintptr_t block[2];
  block[0] = (uintptr_t)buf;
  block[1] = (uintptr_t)size;
  if (size == 0 || semihost(SYS_GET_CMDLINE, block) != 0) return -1;
  return 0;
}

long mcu_open(const char *path, const char *mode) {
  uintptr_t block[3];
  block[0] = (uintptr_t)path;
  block[1] = (uintptr_t)(mode[0] == 'w' ? 5 : 1); /* semihosting's "wb" and "rb" */
  block[2] = (uintptr_t)strlen(path);
  return semihost(SYS_OPEN, block);
}

int mcu_read(long handle, void *buf, size_t n) {
  uintptr_t block[3];
  block[0] = (uintptr_t)handle;
  block[1] = (uintptr_t)buf;
  block[2] = (uintptr_t)n;
  return semihost(SYS_READ, block) == 0 ? 0 : -1; /* returns the bytes NOT read */
}

int mcu_write(long handle, const void *buf, size_t n) {
  uintptr_t block[3];
  block[0] = (uintptr_t)handle;
  block[1] = (uintptr_t)buf;
  block[2] = (uintptr_t)n;
  return semihost(SYS_WRITE, block) == 0 ? 0 : -1;
}

void mcu_close(long handle) {
  uintptr_t block[1];
  block[0] = (uintptr_t)handle;
  (void)semihost(SYS_CLOSE, block);
}

void mcu_print(const char *text) { (void)semihost(SYS_WRITE0, (void *)(uintptr_t)text); }

void mcu_exit(int status) {
  uintptr_t block[2];
  block[0] = ADP_STOPPED_APPLICATION_EXIT;
  block[1] = (uintptr_t)(unsigned)status;
  (void)semihost(SYS_EXIT_EXTENDED, block);
  for (;;) {
  }
}

unsigned long mcu_ticks(void) { return SYST_MASK - (SYST_CVR & SYST_MASK); }

unsigned long mcu_ticks_between(unsigned long start, unsigned long end) { return (end - start) & SYST_MASK; }

static uint32_t *stack_pointer(void) {
  uint32_t *sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

void mcu_paint_stack(void) {
  uint32_t *p;
  counted_from = stack_pointer();
  painted_from = counted_from - PAINT_MARGIN_WORDS;
  for (p = __stack_limit; p < painted_from; ++p) *p = PAINT;
}

size_t mcu_stack_used(void) {
  const uint32_t *p = __stack_limit;
  while (p < painted_from && *p == PAINT) ++p;
  return (size_t)(counted_from - p) * sizeof *p;
}

/* Reset: copy .data, clear .bss, let the FPU run (CP10, CP11 full access), start SysTick on the
 * core clock without interrupt, run main. Handlers stop the program with a message. */
static void reset_handler(void) {
  uint32_t *src = __data_load, *dst;
  for (dst = __data_start; dst < __data_end;) *dst++ = *src++;
  for (dst = __bss_start; dst < __bss_end;) *dst++ = 0;
  SCB_CPACR |= 0xFu << 20;
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  SYST_RVR = SYST_MASK;
  SYST_CVR = 0;
  SYST_CSR = 0x5u; /* CLKSOURCE = core clock, ENABLE */
  mcu_exit(mcu_main());
}

static void fault_handler(void) {
  mcu_print("mcu: fault (hard fault, bus fault, usage fault or NMI)\n");
  mcu_exit(70);
}

typedef struct {
  uint32_t *stack_top;
  void (*handlers[15])(void); /* reset, NMI, hard, memory, bus, usage fault, 4 reserved, SVC, debug, -, PendSV, SysTick */
} vector_table;

__attribute__((section(".vectors"), used)) const vector_table mcu_vectors = {
    __stack_top,
    {reset_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, 0, 0, 0, 0,
     fault_handler, fault_handler, 0, fault_handler, fault_handler}};
