/* mcu_steps.c: the controller step on recorded states, on a Cortex-M board or the host.
 *
 *   mcu_steps STATES OUTPUTS [LIBM]
 *
 * STATES (written by pcvcc.mcu.records): a header of eight uint32 (magic "PCVS", bytes per real,
 * states, the step's solver index, reals per state, nq, np, memory reals), then per state the
 * step's inputs as reals of the model's precision: pcvcc_step_in as it lies in memory (its
 * members are reals: t, q, age, seq, r_p, dr_p, ddr_p, hold), p (np) and the memory (pcvcc_memory).
 * Each state is stepped from its own recorded memory, so the states are independent and every
 * build sees the same inputs. The parameters are checked once, with the first state's (they are
 * the task's in every state), as a firmware checks them when they are set.
 *
 * OUTPUTS: a header of eight uint32 (magic "PCVO", bytes per real, states, output reals, memory
 * reals, ticks of an empty measurement, 0, 0), then per state four uint32 (ticks of the call,
 * stack bytes it used, its status, 0), pcvcc_step_out and the next pcvcc_memory, flat.
 *
 * LIBM: where the libm build (mcu_libm.h) keeps its record; "-" for none.
 *
 * The step is called through the runtime (pcvcc_step) only. Exit status: 0, or 2 for bad
 * arguments or files, 3 when a step returned non-zero. */
#include <stdint.h>
#include <string.h>

#include "mcu_board.h"
#include "mcu_libm.h"
#include "pcvcc_runtime.h"

#define MAGIC_STATES 0x53564350u  /* "PCVS" little-endian */
#define MAGIC_OUTPUTS 0x4F564350u /* "PCVO" */
/* The step's structs are flat arrays of reals: the files move them whole. */
#define IN_REALS (sizeof(pcvcc_step_in) / sizeof(casadi_real))
#define MEMORY_REALS (sizeof(pcvcc_memory) / sizeof(casadi_real))
#define OUT_REALS (sizeof(pcvcc_step_out) / sizeof(casadi_real))
#define STATE_REALS (IN_REALS + PCVCC_NP + MEMORY_REALS)

/* Workspace: one state's inputs, its outputs, and the generated step's work memory. The
 * program's own statics (.bss); the generated objects have none. */
static pcvcc_step_in in;          /* the step's inputs */
static casadi_real p[PCVCC_NP];   /* np: the parameters */
static pcvcc_memory mem, next;
static pcvcc_step_out out;
static pcvcc_work work;

static int fail(const char *what) {
  mcu_print("mcu_steps: error: ");
  mcu_print(what);
  mcu_print("\n");
  return 2;
}

/* Splits args in place at spaces into at most n words; returns how many. */
static int split(char *args, char **words, int n) {
  int count = 0;
  char *p = args;
  while (*p && count < n) {
    while (*p == ' ') *p++ = '\0';
    if (!*p) break;
    words[count++] = p;
    while (*p && *p != ' ') ++p;
  }
  while (*p == ' ') *p++ = '\0';
  return count;
}

/* A measured step: the stack painted below this frame, the clock read just around the call. */
static int measured_step(pcvcc_function step, uint32_t record[4]) {
  unsigned long start, end;
  int rc;
  mcu_paint_stack();
  start = mcu_ticks();
  rc = pcvcc_step(step, &in, p, &mem, &next, &out, &work);
  end = mcu_ticks();
  record[0] = (uint32_t)mcu_ticks_between(start, end);
  record[1] = (uint32_t)mcu_stack_used();
  record[2] = (uint32_t)rc;
  record[3] = 0;
  return rc;
}

int mcu_main(void) {
  char args[1024];
  char *argv[4];
  uint32_t header[8], out_header[8], record[4];
  unsigned long start, end;
  long in_file, out_file;
  pcvcc_function step;
  uint32_t k;
  int argc, failed = 0;

  if (mcu_args(args, sizeof args) != 0) return fail("command line too long");
  argc = split(args, argv, 4); /* argv[0]: the program */
  if (argc != 4) return fail("usage: mcu_steps STATES OUTPUTS LIBM|-");
  in_file = mcu_open(argv[1], "rb");
  if (in_file < 0 || mcu_read(in_file, header, sizeof header) != 0) return fail("cannot read the states file");
  if (header[0] != MAGIC_STATES || header[1] != sizeof(casadi_real) || header[4] != STATE_REALS ||
      header[5] != PCVCC_NQ || header[6] != PCVCC_NP || header[7] != MEMORY_REALS)
    return fail("the states file does not fit this model (precision or sizes)");
  if (header[3] >= PCVCC_N_SOLVERS) return fail("bad solver index");
  step = pcvcc_step_functions[header[3]];
  out_file = mcu_open(argv[2], "wb");
  if (out_file < 0) return fail("cannot write the outputs file");
  if (strcmp(argv[3], "-") != 0 && mcu_libm_open(argv[3]) != 0) return fail("cannot open the libm record");

  start = mcu_ticks();
  end = mcu_ticks();
  out_header[0] = MAGIC_OUTPUTS;
  out_header[1] = sizeof(casadi_real);
  out_header[2] = header[2];
  out_header[3] = OUT_REALS;
  out_header[4] = MEMORY_REALS;
  out_header[5] = (uint32_t)mcu_ticks_between(start, end);
  out_header[6] = out_header[7] = 0;
  if (mcu_write(out_file, out_header, sizeof out_header) != 0) return fail("cannot write the outputs file");

  for (k = 0; k < header[2]; ++k) {
    if (mcu_read(in_file, &in, sizeof in) != 0 || mcu_read(in_file, p, sizeof p) != 0 ||
        mcu_read(in_file, &mem, sizeof mem) != 0)
      return fail("the states file is short");
    if (k == 0 && pcvcc_params_refused(p, NULL, &work) != 0) return fail("the states' parameters are refused");
    memset(&next, 0, sizeof next);
    memset(&out, 0, sizeof out);
    if (measured_step(step, record) != 0) failed = 1;
    mcu_libm_flush();
    if (mcu_write(out_file, record, sizeof record) != 0 || mcu_write(out_file, &out, sizeof out) != 0 ||
        mcu_write(out_file, &next, sizeof next) != 0)
      return fail("cannot write the outputs file");
  }
  mcu_close(out_file);
  mcu_close(in_file);
  mcu_libm_close();
  if (mcu_libm_misses() > 0) {
    mcu_print("mcu_steps: some libm arguments were not in the record\n");
    return 4;
  }
  return failed ? 3 : 0;
}
