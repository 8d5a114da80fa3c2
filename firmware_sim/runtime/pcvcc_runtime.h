/* pcvcc_runtime.h: the hand-written runtime around one generated controller: what a firmware
 * links beside the generated <name>_controller.c, and what the harness, the FMU and the MCU
 * programs share.
 *
 * It includes only the generated pcvcc_model.h (the firmware interface: no task, path, plant or
 * log), needs no libc beyond <string.h>, no heap and no static state: everything lives in the
 * caller's structs, whose arrays carry their shape in a comment (TinyMPC style).
 *
 * Two levels:
 * - pcvcc_controller: what a firmware main holds. Its parameters are checked when they are set
 *   (pcvcc_controller_set_params: the generated check, the previous parameters kept on a refusal),
 *   never per period; until a set succeeded every step commands omega = 0 with fault
 *   PCVCC_FAULT_PARAM. Each pcvcc_controller_step does only the period's work and alternates two
 *   memories (no copy of the memory per call).
 * - pcvcc_step: one stateless call of a generated step on the caller's memory (the FMU and the
 *   harness keep their own).
 *
 * Numbers are casadi_real, the generated code's type: double, or float for a model generated in
 * single precision (firmware for single-precision FPUs).
 */
#ifndef PCVCC_RUNTIME_H
#define PCVCC_RUNTIME_H

#include <stddef.h>

#include "pcvcc_model.h"

#define PCVCC_STATIC_ASSERT(name, cond) typedef char pcvcc_assert_##name[(cond) ? 1 : -1]

/* Work memory of one generated call (CasADi's arg, res, iw, w), sized for the largest. The
 * controller's functions read and write every port: connect them all. */
typedef struct {
  const casadi_real *arg[PCVCC_MAX_SZ_ARG]; /* max sz_arg: input pointers */
  casadi_real *res[PCVCC_MAX_SZ_RES];       /* max sz_res: output pointers */
  casadi_int iw[PCVCC_MAX_SZ_IW];           /* max sz_iw */
  casadi_real w[PCVCC_MAX_SZ_W];            /* max sz_w */
} pcvcc_work;

/* Every port unconnected (a call must then connect each of its ports). */
void pcvcc_clear_ports(pcvcc_work *work);

/* The memory a run starts from: zeros. */
void pcvcc_memory_reset(pcvcc_memory *mem);

/* The step's inputs a caller has nothing to say about: the age unknown (-1: the configured
 * delay), the path's curvature 0, a hold of one period; the rest zeros. */
void pcvcc_step_in_defaults(pcvcc_step_in *in);

/* The generated parameter check: the number of refused entries of p (0: valid), the first in
 * *first (when not NULL); -1 when the generated function failed. */
int pcvcc_params_refused(const casadi_real *p, int *first, pcvcc_work *work);

/* The generated memory check (a memory restored from outside, e.g. an FMU state): the number of
 * refused entries of s and mem (0: the step could have written it), the first in *first (s's
 * entries first, then mem's). */
int pcvcc_memory_refused(const pcvcc_memory *mem, int *first, pcvcc_work *work);

/* Entry `index` of the parameter vector in words: "zeta" or "omega_min[3]", its unit and range:
 * "omega_min[3] [rad/s]: allowed [-1e+09, 0]"; an entry a fixed-geometry build folded, its value
 * there: "theta_max[3] [rad]: differs from the fixed-geometry build's 3.0426". Returns the length
 * written (buf always terminated). */
size_t pcvcc_param_words(int index, char *buf, size_t size);

/* One controller step: `mem` is the memory it starts from, `next` receives the memory after it
 * (`next` must not be `mem`: the generated step may write an output before it has read all of its
 * inputs). The parameters `p` must have passed the check. Returns 0, or the generated function's
 * non-zero status (then `next` holds nothing to keep). */
int pcvcc_step(pcvcc_function step, const pcvcc_step_in *in, const casadi_real *p, const pcvcc_memory *mem,
               pcvcc_memory *next, pcvcc_step_out *out, pcvcc_work *work);

/* The controller a firmware holds (see the top of this file). */
typedef struct {
  casadi_real p[PCVCC_NP]; /* np: the parameters in use; set only through pcvcc_controller_set_params */
  int ready;               /* 1: p passed the check */
  pcvcc_function step;     /* the solver's generated step */
  pcvcc_memory mem[2];     /* 2: the memory now and the next, alternating */
  int now;                 /* which of mem is now */
  pcvcc_work work;         /* the generated calls' work memory */
} pcvcc_controller;

/* A controller of solver PCVCC_SOLVER_* with zero memory and no parameters yet. */
void pcvcc_controller_init(pcvcc_controller *c, int solver);

/* Check p and take it: 0, or 1 + the index of the first refused entry (the previous parameters
 * kept; pcvcc_param_words names it), or -1 when the generated check failed. */
int pcvcc_controller_set_params(pcvcc_controller *c, const casadi_real *p);

/* One period: the command for `in` into out. Without accepted parameters: omega = 0, fault
 * PCVCC_FAULT_PARAM. Returns 0 or the generated step's status (then the memory is kept). */
int pcvcc_controller_step(pcvcc_controller *c, const pcvcc_step_in *in, pcvcc_step_out *out);

/* The fault bits of `code` in words ("non-finite input, stale sensor"; "healthy" for 0), written
 * into buf (size bytes, always terminated). Returns the length written. */
size_t pcvcc_fault_words(int code, char *buf, size_t size);

#endif /* PCVCC_RUNTIME_H */
