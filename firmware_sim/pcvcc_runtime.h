/* pcvcc_runtime.h: the hand-written runtime around one generated controller, shared by the
 * harness (harness.c), the FMU wrapper (fmu2.c) and any firmware that links the controller.
 *
 * It wires the generated functions' ports (CasADi's arg/res arrays) to named buffers, so that
 * no program repeats the wiring: a controller step (pcvcc_step) and a desired path
 * (pcvcc_path_at), and it puts fault codes into words. It includes only the generated
 * pcvcc_model.h, needs no libc beyond <string.h>, no heap and no static state: everything lives
 * in the caller's structs, whose arrays carry their shape in a comment (TinyMPC style).
 *
 * Its numbers are casadi_real, the generated code's type: double, or float for a model generated
 * in single precision (firmware for single-precision FPUs). Two layout rules hold for every model
 * (checked below), so that a program can move a step's inputs and outputs as flat arrays of reals
 * (the MCU programs read recorded states that way): pcvcc_memory holds, in port order, every step
 * input X that has an output X_next; pcvcc_step_out every other output, in port order.
 */
#ifndef PCVCC_RUNTIME_H
#define PCVCC_RUNTIME_H

#include <stddef.h>

#include "pcvcc_model.h"

/* The wiring below fits the step's and path's ports; a model whose ports do not fit stops here. */
#define PCVCC_STATIC_ASSERT(name, cond) typedef char pcvcc_assert_##name[(cond) ? 1 : -1]
PCVCC_STATIC_ASSERT(one_time_input, PCVCC_STEP_IN_T_SIZE == 1 && PCVCC_PATH_IN_T_SIZE == 1);
PCVCC_STATIC_ASSERT(s_loops, PCVCC_STEP_OUT_S_NEXT_SIZE == PCVCC_STEP_IN_S_SIZE);
PCVCC_STATIC_ASSERT(memory_loops, PCVCC_STEP_IN_MEM_SIZE == PCVCC_STEP_OUT_MEM_NEXT_SIZE &&
                    PCVCC_STEP_IN_MEM_SIZE == PCVCC_MEM_SIZE && PCVCC_STEP_IN_SEQ_SIZE == 1 &&
                    PCVCC_STEP_IN_HOLD_SIZE == 1 && PCVCC_STEP_OUT_FAULT_SIZE == 1);
PCVCC_STATIC_ASSERT(path_feeds_step, PCVCC_PATH_OUT_R_P_SIZE == PCVCC_STEP_IN_R_P_SIZE &&
                    PCVCC_PATH_OUT_DR_P_SIZE == PCVCC_STEP_IN_DR_P_SIZE);
PCVCC_STATIC_ASSERT(one_error, PCVCC_STEP_OUT_TRACK_ERR_SIZE == 1);

/* Work memory of one generated call (CasADi's arg, res, iw, w), sized for the largest. */
typedef struct {
  const casadi_real *arg[PCVCC_MAX_SZ_ARG]; /* max sz_arg: input pointers, NULL reads as zeros */
  casadi_real *res[PCVCC_MAX_SZ_RES];       /* max sz_res: output pointers, NULL is not written */
  casadi_int iw[PCVCC_MAX_SZ_IW];           /* max sz_iw */
  casadi_real w[PCVCC_MAX_SZ_W];            /* max sz_w */
} pcvcc_work;

/* The controller's memory from one period to the next: zeros at the start (pcvcc_memory_reset). */
typedef struct {
  casadi_real s[PCVCC_STEP_IN_S_SIZE];     /* 6: auxiliary state s of the DNN (Eq. 26) */
  casadi_real mem[PCVCC_STEP_IN_MEM_SIZE]; /* the estimator's, lag model's and monitors' memory
                                              (pcvcc/controller/memory.py) */
} pcvcc_memory;

/* What one controller step is given besides its memory. */
typedef struct {
  casadi_real t;           /* 1: time of the period [s] */
  const casadi_real *q;    /* nq: measured configuration */
  const casadi_real *r_p;  /* 6: desired end-effector points [m] */
  const casadi_real *dr_p; /* 6: their rates [m/s] */
  const casadi_real *p;    /* np: parameter vector (pcvcc/controller/params.py) */
  casadi_real seq;         /* 1: the measurement's sequence counter; it changes with every fresh q */
  casadi_real hold;        /* 1: the periods this command will be held (1 but for a long FMU step) */
} pcvcc_step_in;

/* What one controller step returns. */
typedef struct {
  casadi_real omega[PCVCC_STEP_OUT_OMEGA_SIZE];   /* n_omega: commanded velocities [rad/s] */
  casadi_real fault;                              /* 1: PCVCC_FAULT_* bits, 0 when healthy */
  casadi_real track_err;                          /* 1: |r_p - r| by the step's own kinematics [m] */
  casadi_real active[PCVCC_STEP_OUT_ACTIVE_SIZE]; /* n_omega: +1 / -1 on the upper / lower bound, 0 inside */
  casadi_real r[PCVCC_STEP_OUT_R_SIZE];           /* 6: the step's r [m] */
  casadi_real s_l[PCVCC_STEP_OUT_S_L_SIZE];       /* 3: the step's left mount point [m] */
} pcvcc_step_out;

/* The layout rules above, as sizes: the memory and the outputs are flat arrays of reals. */
#define PCVCC_MEMORY_REALS (PCVCC_STEP_IN_S_SIZE + PCVCC_STEP_IN_MEM_SIZE)
#define PCVCC_STEP_OUT_REALS (PCVCC_STEP_OUT_OMEGA_SIZE + PCVCC_STEP_OUT_FAULT_SIZE + \
                              PCVCC_STEP_OUT_TRACK_ERR_SIZE + PCVCC_STEP_OUT_ACTIVE_SIZE + \
                              PCVCC_STEP_OUT_R_SIZE + PCVCC_STEP_OUT_S_L_SIZE)
PCVCC_STATIC_ASSERT(memory_is_flat, sizeof(pcvcc_memory) == PCVCC_MEMORY_REALS * sizeof(casadi_real) &&
                    PCVCC_MEMORY_REALS + PCVCC_STEP_OUT_REALS == PCVCC_STEP_N_OUT_REALS);
PCVCC_STATIC_ASSERT(outputs_are_flat, sizeof(pcvcc_step_out) == PCVCC_STEP_OUT_REALS * sizeof(casadi_real));

/* Every port unconnected: inputs read as zeros, outputs are not written. */
void pcvcc_clear_ports(pcvcc_work *work);

/* The memory a run starts from. */
void pcvcc_memory_reset(pcvcc_memory *mem);

/* One controller step: `mem` is the memory it starts from, `next` receives the memory after it.
 * `next` must not be `mem`: the generated step may write an output before it has read all of
 * its inputs. A caller that keeps one memory copies `next` back after a successful step; callers
 * that alternate two copy nothing (a firmware loop need not pay for a copy of the memory, nor
 * hold a third one on the stack). Returns 0, or the generated function's non-zero status (then
 * `next` holds nothing to keep). */
int pcvcc_step(pcvcc_function step, const pcvcc_step_in *in, const pcvcc_memory *mem, pcvcc_memory *next,
               pcvcc_step_out *out, pcvcc_work *work);

/* A desired path at time t: r_p (6) [m] and r_p' (6) [m/s]. Returns 0 or the function's status. */
int pcvcc_path_at(pcvcc_function path, casadi_real t, casadi_real *r_p, casadi_real *dr_p, pcvcc_work *work);

/* The fault bits of `code` in words ("non-finite input, stale sensor"; "healthy" for 0), written
 * into buf (size bytes, always terminated). Returns the length written. */
size_t pcvcc_fault_words(int code, char *buf, size_t size);

#endif /* PCVCC_RUNTIME_H */
