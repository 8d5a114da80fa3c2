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

/* Call statuses: the values of fmi2Status and fmi3Status. */
typedef enum { FMU_OK = 0, FMU_WARNING = 1, FMU_DISCARD = 2, FMU_ERROR = 3 } fmu_status;

/* What a row of the rendered variable table names (PCVCC_FMU_VARIABLES). */
typedef enum { FMU_T_REAL, FMU_T_INTEGER, FMU_T_ENUMERATION } fmu_type;
typedef enum {
  FMU_F_TIME, FMU_F_Q, FMU_F_AGE, FMU_F_R_P, FMU_F_DR_P, FMU_F_DDR_P, FMU_F_SEQ, FMU_F_P, FMU_F_TASK, FMU_F_SOLVER,
  FMU_F_ON_FAULT, FMU_F_OUTPUT_HOLD,
  FMU_F_OMEGA, FMU_F_TRACK_ERR, FMU_F_FAULT, FMU_F_ACTIVE, FMU_F_S
} fmu_field;
typedef enum { FMU_A_INDEPENDENT, FMU_A_INPUT, FMU_A_TUNABLE, FMU_A_FIXED, FMU_A_OUTPUT, FMU_A_LOCAL } fmu_access;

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

/* The FMI states an entry point may be called in (a bit each). */
typedef enum {
  FMU_INSTANTIATED = 1,
  FMU_INITIALIZATION = 2,
  FMU_STEP_MODE = 4,   /* FMI 2.0 "step complete", FMI 3.0 Step Mode */
  FMU_STEP_FAILED = 8, /* FMI 2.0 after fmi2Discard: the run ended (on_fault = end) */
  FMU_TERMINATED = 16,
  FMU_ERROR_STATE = 32
} fmu_phase;
#define FMU_ANY_PHASE 63u
/* An unused parameter, marked as the Modelica Reference-FMUs do. */
#define UNUSED(x) (void)(x)
#define FMU_READABLE (FMU_INITIALIZATION | FMU_STEP_MODE | FMU_STEP_FAILED | FMU_TERMINATED | FMU_ERROR_STATE)
#define FMU_SETTABLE (FMU_INSTANTIATED | FMU_INITIALIZATION | FMU_STEP_MODE)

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

/* The wrapper's logger: the text is final (no format). */
typedef void (*fmu_emit_fn)(void *env, const char *instance, fmu_status status, const char *category,
                            const char *text);

/* The wrapper's heap for FMU states: zeroed memory, or NULL (FMI 2.0: the importer's
 * allocateMemory / freeMemory; FMI 3.0, which has no memory callbacks: calloc / free). */
typedef void *(*fmu_alloc_fn)(void *env, size_t bytes);
typedef void (*fmu_free_fn)(void *env, void *block);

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

/* What a doStep reached. */
typedef struct {
  int terminate;        /* 1: the FMU ended the run (on_fault = end) */
  double reached;       /* the FMU's time on return [s] */
} fmu_step_result;

/* Life cycle */
void fmu_init(fmu_core *c, const char *name, int logging_on, fmu_emit_fn emit, fmu_alloc_fn alloc,
              fmu_free_fn release, void *env);
int fmu_allowed(fmu_core *c, const char *fn, unsigned phases); /* 1, or 0 after logging why not */
void fmu_reset(fmu_core *c);
fmu_status fmu_set_debug_logging(fmu_core *c, const char *fn, int on, size_t n, const char *const categories[]);
fmu_status fmu_setup(fmu_core *c, const char *fn, double start_time);
/* Exit initialization: the parameters are checked (Error with a message naming the first refused
 * entry and its range; the FMU stays in initialization mode to be set right). */
fmu_status fmu_exit_initialization(fmu_core *c, const char *fn);

/* One communication step from t_c = tc over H. end_status is what an ended run returns (FMI 2.0:
 * FMU_DISCARD; FMI 3.0: FMU_OK, with terminateSimulation); early: the run may end before t_c + H. */
fmu_status fmu_do_step(fmu_core *c, const char *fn, double tc, double H, fmu_status end_status, int early,
                       fmu_step_result *result);

/* Variables. Types: a mask of 1 << FMU_T_* the call accepts. Values are flat: a variable of count
 * n takes n of them; n_values must be the sum. Integers go through long long. */
fmu_status fmu_get_reals(fmu_core *c, const char *fn, const unsigned int vr[], size_t nvr, double values[],
                         size_t n_values);
fmu_status fmu_set_reals(fmu_core *c, const char *fn, const unsigned int vr[], size_t nvr, const double values[],
                         size_t n_values);
typedef void (*fmu_store_fn)(void *values, size_t i, long long v);
typedef long long (*fmu_load_fn)(const void *values, size_t i);
fmu_status fmu_get_integers(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr,
                            void *values, size_t n_values, fmu_store_fn store);
fmu_status fmu_set_integers(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr,
                            const void *values, size_t n_values, fmu_load_fn load);
/* A call naming a type the FMU has no variables of (Boolean, String, ...): refused unless empty. */
fmu_status fmu_no_variables(fmu_core *c, const char *fn, const char *type, unsigned phases, const void *vr,
                            size_t nvr, const void *values, size_t n_values);

/* FMU states (FMI 2.0 2.1.8, FMI 3.0 2.2.6): copies of fmu_state on the wrapper's heap, handed to
 * the importer as opaque pointers (`arg` names the importer's argument in messages: "FMUstate" in
 * FMI 2.0, "FMUState" in 3.0). Get writes the instance's state into *slot (a new copy when *slot
 * is NULL), Set restores one, Free releases *slot and sets it NULL; a serialized state is
 * FMU_SERIAL_TAG, the GUID, the state's bytes (this build only) and a checksum over all of them.
 * Every call refuses, logging why, a pointer that is not a live state of this FMU and a buffer of
 * the wrong size. A deserialized state is validated before it is taken (fmu_state_problem): its
 * checksum, every enumeration and count in range, its time finite and on the sample grid, its
 * parameters as the check on set has them, its memory as the step could have written it; any
 * other is refused with Error and the reason, so no restored state can crash or hang a doStep. */
#define FMU_SERIAL_TAG "pcvcc-fmu-state-3"
typedef struct {
  char tag[32];  /* FMU_SERIAL_TAG */
  char guid[48]; /* PCVCC_FMU_GUID */
  fmu_state state;
  unsigned long long checksum; /* FNV-1a (64 bit) of every byte before it */
} fmu_serialized;

/* Why a state may not be taken (NULL: it may), written for a message. */
const char *fmu_state_problem(fmu_core *c, const fmu_state *st, char *why, size_t size);
fmu_status fmu_get_state(fmu_core *c, const char *fn, const char *arg, void **slot);
fmu_status fmu_set_state(fmu_core *c, const char *fn, const char *arg, void *state);
fmu_status fmu_free_state(fmu_core *c, const char *fn, const char *arg, void **slot);
fmu_status fmu_state_size(fmu_core *c, const char *fn, const char *arg, void *state, size_t *size);
fmu_status fmu_serialize_state(fmu_core *c, const char *fn, const char *arg, void *state, unsigned char *bytes,
                               size_t size);
fmu_status fmu_deserialize_state(fmu_core *c, const char *fn, const char *arg, const unsigned char *bytes,
                                 size_t size, void **slot);

/* Logging and checks the wrappers share. */
void fmu_log(fmu_core *c, fmu_status status, int category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* The longest message the core formats (longer ones are cut); wrappers size their buffers by it. */
#define FMU_MESSAGE_SIZE 768
#define FMU_ERROR_LOG(c, ...) fmu_log((c), FMU_ERROR, PCVCC_FMU_CAT_ERROR, __VA_ARGS__)
int fmu_null(fmu_core *c, const char *fn, const char *what, const void *ptr, size_t n); /* 1 if NULL with n > 0 */
int fmu_null_pointer(fmu_core *c, const char *fn, const char *what, const void *ptr);   /* 1 if NULL */
const char *fmu_phase_name(fmu_phase p);

#endif /* PCVCC_FMU_H */
