/* pcvcc_fmu.h: the controller FMU's core, independent of the FMI version: the FMI 2.0 and FMI 3.0
 * wrappers (fmu2.c, fmu3.c) are thin adapters over it. Hand-written and model-independent:
 * everything about the model comes from the rendered pcvcc_fmu_config.h (the variable table,
 * GUID, log categories; codegen/fmu_header.py) and the <name>_config.h it includes; the step and
 * the path are wired by the runtime the harness uses (pcvcc_runtime.h).
 *
 * A sampled controller. The controller steps at its sample instants t_k = k h, on the absolute
 * period grid, whatever the master's communication steps: a doStep from t_c to t_c + H runs the
 * step at every instant t_k in [t_c, t_c + H) (an instant within PCVCC_FMU_TIME_TOLERANCE periods
 * of t_c + H belongs to the next doStep, which it then starts), each with the inputs as the master
 * set them at t_c (held, as a zero-order-hold master gives them) and each one period long (the
 * step's hold = 1). Outputs are those of the last instant, held until the next: a doStep with no
 * instant inside leaves them as they were. So any step size and start time works, 0.5 ms or
 * 16 ms, and a doStep of k periods equals k one-period doSteps with the same inputs. That is the
 * default, parameter output_hold = instant. A master whose step is longer than h then shows its
 * plant only each doStep's last command, held over the whole step, which a law designed for one
 * period does not survive. With output_hold = step the FMU is told so: each doStep must span a
 * whole number k >= 1 of periods from a sample instant, and the controller steps once, at its
 * first instant, with the command designed for the k periods it is held (the generated step's
 * `hold` input = k), so that the loop holds at a 10 ms master step with the 1 kHz model.
 *
 * The measurement's freshness (the stale-sensor fault needs it). Until seq changes from its value
 * when initialization ended, every sample instant takes q as fresh: the step is given a seq of
 * its own, k + 0.5, new every instant and never an Integer the master could set, and no stale
 * check can trip. The first change of seq arms the check for the rest of the run (Reset disarms
 * it): from then on the step gets the master's seq, so q is fresh only at an instant where seq
 * differs from the previous instant's, a held q is predicted over its age, and stale_periods
 * periods without a fresh one stop the robot (FAULT_STALE). A generic master that never drives
 * seq therefore runs to its stop time; a master that counts its measurements gets the check.
 *
 * Stopping faults (PCVCC_FAULT_STOPPING: omega = 0). Parameter on_fault: continue (default) runs
 * on, omega = 0 while the fault lasts, as the firmware does; the doStep in which a stop begins
 * returns a warning. end ends the run at the fault's sample instant t_f: the FMU's time becomes
 * t_f and no further step runs; the FMI 2.0 wrapper returns fmi2Discard with fmi2Terminated true
 * and fmi2LastSuccessfulTime t_f (FMI 2.0 4.2.3), the FMI 3.0 one terminateSimulation (returning
 * early at t_f when the importer allows it, FMI 3.0 4.2.1).
 *
 * Logging. A message goes out only when its category is enabled (FMI 2.0.3 2.1.5, FMI 3.0 2.3.1):
 * instantiation enables none without loggingOn (the logger is then never called, errors included)
 * and PCVCC_FMU_CATEGORIES_LOGGING_ON with it (FMI 3.0: all categories; FMI 2.0: all but logCalls).
 * SetDebugLogging with no categories switches all of them to loggingOn. With categories and
 * loggingOn false it switches those off; with loggingOn true, FMI 2.0 leaves exactly those on
 * (2.1.5: "only debug messages according to the categories argument shall be output") and FMI 3.0
 * switches those on, the others as they were (2.3.1: its example turns all off first).
 *
 * Every entry point checks the instance state it may be called in and NULL arrays; a refused
 * call changes nothing. No heap: the wrappers allocate the fmu_core.
 */
#ifndef PCVCC_FMU_H
#define PCVCC_FMU_H

#include <stddef.h>

#include "pcvcc_tasks.h"

#include "fmu_types.h"

typedef enum {
  FMU_F_TIME, FMU_F_Q, FMU_F_AGE, FMU_F_R_P, FMU_F_DR_P, FMU_F_DDR_P, FMU_F_SEQ, FMU_F_P, FMU_F_TASK, FMU_F_SOLVER,
  FMU_F_ON_FAULT, FMU_F_OUTPUT_HOLD,
  FMU_F_OMEGA, FMU_F_TRACK_ERR, FMU_F_FAULT, FMU_F_ACTIVE, FMU_F_S
} fmu_field;
typedef struct {
  const char *name;    /* its name in modelDescription.xml */
  fmu_type type;
  fmu_field field;     /* where it lives */
  int offset;          /* its first entry there */
  int count;           /* its entries: > 1 for an FMI 3.0 array */
  fmu_access access;
  int has_range;       /* Integer / Enumeration settings: min..max enforced */
  long min, max;
  const char *allowed; /* the allowed values in words, for messages */
} fmu_variable;

#include "pcvcc_fmu_config.h"

extern const fmu_variable fmu_variables[PCVCC_FMU_N_VARIABLES];

/* Settings: what the master sets (inputs and parameters). */
typedef struct {
  double q[PCVCC_FMU_N_Q];       /* nq: measured configuration */
  double age;                    /* 1: the reading's age [periods]; -1: unknown (the configured delay) */
  double r_p[PCVCC_FMU_N_R_P];   /* 6: desired points [m] (task = inputs) */
  double dr_p[PCVCC_FMU_N_DR_P]; /* 6: their rates [m/s] (task = inputs) */
  double ddr_p[PCVCC_FMU_N_DDR_P]; /* 6: their second derivatives [m/s^2] (task = inputs) */
  double p[PCVCC_FMU_N_P];       /* np: controller parameters (ParamLayout), checked when set; counts as whole doubles */
  int seq;                       /* 1: the measurement's sequence counter */
  int task;                      /* 1: 0 = path inputs, i = the i-th task's generated path */
  int solver;                    /* 1: 0 = the task's, PCVCC_FMU_SOLVER_TRACKING, _ADJUST */
  int on_fault;                  /* 1: 0 = continue, PCVCC_FMU_ON_FAULT_END */
  int output_hold;               /* 1: 0 = instant, PCVCC_FMU_OUTPUT_HOLD_STEP, PCVCC_FMU_OUTPUT_HOLD_FREE */
} fmu_settings;

/* Dynamics: time, the sample grid and the controller's memory. */
typedef struct {
  double time;        /* 1: the FMU's time [s]: where the last doStep ended (or the run ended) */
  double k_next;      /* 1: the next sample instant's index, t = k_next h (whole, |k| < 2^52) */
  pcvcc_memory mem;   /* the step's memory: s (the FMU's local s) and the rest */
  int seq_ref;        /* 1: seq when initialization ended; a change arms the stale check */
  int armed;          /* 1: 1 once seq has changed */
  int ended;          /* 1: 1 once the FMU ended the run (on_fault = end) */
} fmu_dynamics;

/* Outputs: the last sample instant's. */
typedef struct {
  double omega[PCVCC_FMU_N_OMEGA]; /* n_omega: commanded velocities [rad/s] */
  double track_err;                /* 1: |r_p - r| [m] */
  int fault;                       /* 1: PCVCC_FAULT_* bits */
  int active[PCVCC_FMU_N_ACTIVE];  /* n_omega: +1 / -1 on the upper / lower bound */
} fmu_outputs;

/* Everything a saved FMU state holds: plain data, copied whole. */
typedef struct {
  fmu_phase phase;
  fmu_settings set;
  fmu_dynamics dyn;
  fmu_outputs out;
} fmu_state;

/* Workspace of one step call. */
typedef struct {
  pcvcc_step_in in;  /* the step's inputs at the instant */
  pcvcc_step_out out;
  pcvcc_memory next; /* the memory after the step, kept in dyn.mem once it succeeded */
  pcvcc_work work;
  pcvcc_sim_work sim;
} fmu_workspace;

typedef struct {
  fmu_emit_fn emit;    /* the importer's logger, through the wrapper */
  fmu_alloc_fn alloc;  /* the heap FMU states live on */
  fmu_free_fn release;
  void *env;           /* passed back to emit, alloc and release */
  char name[128];      /* instance name (truncated copy) */
  unsigned categories; /* bit PCVCC_FMU_CAT_*: that category logs */
  fmu_state st;
  fmu_workspace ws;
} fmu_core;

#define FMU_SERIAL_TAG "pcvcc-fmu-state-3" /* a serialized controller state (fmu_api.h) */

#include "fmu_api.h"

#endif /* PCVCC_FMU_H */
