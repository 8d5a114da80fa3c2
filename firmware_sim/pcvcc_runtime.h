/* pcvcc_runtime.h: the hand-written runtime around one generated controller, shared by the
 * harness (harness.c), the FMU wrapper (fmu2.c) and any firmware that links the controller.
 *
 * It wires the generated functions' ports (CasADi's arg/res arrays) to named buffers, so that
 * no program repeats the wiring: a controller step (pcvcc_step) and a desired path
 * (pcvcc_path_at), and it puts fault codes into words. It includes only the generated
 * pcvcc_model.h, needs no libc beyond <string.h>, no heap and no static state: everything lives
 * in the caller's structs, whose arrays carry their shape in a comment (TinyMPC style).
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
  double s[PCVCC_STEP_IN_S_SIZE];     /* 6: auxiliary state s of the DNN (Eq. 26) */
  double mem[PCVCC_STEP_IN_MEM_SIZE]; /* the estimator's, lag model's and monitors' memory
                                         (pcvcc/controller/memory.py) */
} pcvcc_memory;

/* What one controller step is given besides its memory. */
typedef struct {
  double t;           /* 1: time of the period [s] */
  const double *q;    /* nq: measured configuration */
  const double *r_p;  /* 6: desired end-effector points [m] */
  const double *dr_p; /* 6: their rates [m/s] */
  const double *p;    /* np: parameter vector (pcvcc/controller/params.py) */
  double seq;         /* 1: the measurement's sequence counter; it changes with every fresh q */
  double hold;        /* 1: the periods this command will be held (1 but for a long FMU step) */
} pcvcc_step_in;

/* What one controller step returns. */
typedef struct {
  double omega[PCVCC_STEP_OUT_OMEGA_SIZE];   /* n_omega: commanded velocities [rad/s] */
  double fault;                              /* 1: PCVCC_FAULT_* bits, 0 when healthy */
  double track_err;                          /* 1: |r_p - r| by the step's own kinematics [m] */
  double active[PCVCC_STEP_OUT_ACTIVE_SIZE]; /* n_omega: +1 / -1 on the upper / lower bound, 0 inside */
  double r[PCVCC_STEP_OUT_R_SIZE];           /* 6: the step's r [m] */
  double s_l[PCVCC_STEP_OUT_S_L_SIZE];       /* 3: the step's left mount point [m] */
} pcvcc_step_out;

/* Every port unconnected: inputs read as zeros, outputs are not written. */
void pcvcc_clear_ports(pcvcc_work *work);

/* The memory a run starts from. */
void pcvcc_memory_reset(pcvcc_memory *mem);

/* One controller step: `mem` is the memory it starts from, `next` receives the memory after it
 * (it may be `mem`). Returns 0, or the generated function's non-zero status. */
int pcvcc_step(pcvcc_function step, const pcvcc_step_in *in, const pcvcc_memory *mem, pcvcc_memory *next,
               pcvcc_step_out *out, pcvcc_work *work);

/* A desired path at time t: r_p (6) [m] and r_p' (6) [m/s]. Returns 0 or the function's status. */
int pcvcc_path_at(pcvcc_function path, double t, double *r_p, double *dr_p, pcvcc_work *work);

/* The fault bits of `code` in words ("non-finite input, stale sensor"; "healthy" for 0), written
 * into buf (size bytes, always terminated). Returns the length written. */
size_t pcvcc_fault_words(int code, char *buf, size_t size);

#endif /* PCVCC_RUNTIME_H */
