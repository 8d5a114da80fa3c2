/* FMI 2.0 Co-Simulation wrapper of one generated model: the controller step as an FMU.
 *
 * Hand-written, model-independent: everything about the model comes from pcvcc_fmu_config.h
 * (value references, sizes, GUID; rendered by codegen/fmu_xml.py with modelDescription.xml)
 * and the <name>_config.h it includes (dimensions, period, task table, step functions). The
 * step's and path's wiring is the runtime's (pcvcc_runtime.h), shared with the harness. The FMI
 * headers come from the importer's tool (fmpy ships them; `pcvcc fmu` takes them from there).
 *
 * Semantics of a communication step (kept identical in run_python(..., hold=k), the Python
 * "hold" backend, pcvcc/backends/python.py):
 *
 *   At a communication point t_n the master has set q(t_n) (and seq). The master's plant holds
 *   the outputs of doStep(t_n, H = k h) over [t_n, t_n + H], so doStep runs one controller step
 *   at t_n, told that its command is held for k periods (the step's `hold`: the law is designed
 *   for k h, and its model advances by k h); the path, when built in (task > 0), is evaluated
 *   at t_n. The step gets the master's seq as it is: a seq unchanged since the previous doStep
 *   is a held measurement, which the step predicts over its age, and one unchanged for
 *   stale_periods periods trips the STALE fault. With k = 1 this is exactly the harness's loop
 *   (firmware_sim/harness.c).
 *
 * The FMU's time is a whole number of periods k_int (t = k_int h, the harness's expression), so
 * it never drifts; a communication point or step size off a whole number of periods (beyond
 * PCVCC_FMU_TIME_TOLERANCE / PCVCC_FMU_STEP_TOLERANCE periods) is refused with fmi2Error.
 *
 * Faults: a doStep whose controller step reports a stopping fault (PCVCC_FAULT_STOPPING:
 * omega = 0) returns fmi2Discard with a message naming the fault; its outputs are valid. The
 * instance is then in the FMI state "step failed": the master rolls back with fmi2SetFMUstate,
 * or terminates / resets. A non-finite value set with fmi2SetReal is accepted (fmi2Warning with
 * a message): it reaches the step as it is, which stops the robot with FAULT_INPUT, so the
 * generated fault handling is the only one.
 *
 * Every entry point checks the instance (NULL or not one of ours: fmi2Error, nothing to log
 * to), the state it may be called in, NULL arrays (when n > 0) and value references, and
 * reports through the logger callback. A refused call changes nothing. Memory comes from the
 * importer's allocateMemory / freeMemory; the rest is fixed-size.
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "pcvcc_fmu_config.h"
#include "pcvcc_runtime.h"

#define FMU_STATIC_ASSERT(name, cond) typedef char fmu_assert_##name[(cond) ? 1 : -1]
FMU_STATIC_ASSERT(q_is_the_step_input, PCVCC_FMU_N_Q == PCVCC_STEP_IN_Q_SIZE);
FMU_STATIC_ASSERT(path_inputs_feed_step, PCVCC_FMU_N_R_P == PCVCC_STEP_IN_R_P_SIZE &&
                  PCVCC_FMU_N_DR_P == PCVCC_STEP_IN_DR_P_SIZE);
FMU_STATIC_ASSERT(p_is_the_step_input, PCVCC_FMU_N_P == PCVCC_STEP_IN_P_SIZE);
FMU_STATIC_ASSERT(s_is_the_steps, PCVCC_FMU_N_S == PCVCC_STEP_IN_S_SIZE);
FMU_STATIC_ASSERT(outputs_are_the_steps, PCVCC_FMU_N_OMEGA == PCVCC_STEP_OUT_OMEGA_SIZE &&
                  PCVCC_FMU_N_ACTIVE == PCVCC_STEP_OUT_ACTIVE_SIZE);
FMU_STATIC_ASSERT(default_task_exists, PCVCC_FMU_DEFAULT_TASK >= 1 && PCVCC_FMU_DEFAULT_TASK <= PCVCC_N_TASKS);

#define INSTANCE_MAGIC 0x50435643u /* "PCVC": a live instance */
#define SNAPSHOT_MAGIC 0x50435653u /* "PCVS": an FMU state from fmi2GetFMUstate */
#define SERIAL_TAG "pcvcc-fmu2-state-1"
#define MAX_STEPS_PER_DO_STEP 1000000000.0
#define MESSAGE_SIZE 768

/* The FMI 2.0 Co-Simulation states an entry point may be called in (a bit each). */
typedef enum {
  INSTANTIATED = 1,
  INITIALIZATION = 2,
  STEP_COMPLETE = 4,
  STEP_FAILED = 8,
  TERMINATED = 16,
  ERROR_STATE = 32
} Phase;
#define ANY_PHASE (INSTANTIATED | INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE)
#define READABLE (INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE)

/* Settings: what the master sets (inputs and parameters). */
typedef struct {
  double q[PCVCC_FMU_N_Q];       /* nq: measured configuration */
  double r_p[PCVCC_FMU_N_R_P];   /* 6: desired points [m] (task = 0) */
  double dr_p[PCVCC_FMU_N_DR_P]; /* 6: their rates [m/s] (task = 0) */
  double p[PCVCC_FMU_N_P];       /* np: controller parameters (ParamLayout) */
  int seq;                       /* 1: the measurement's sequence counter */
  int task;                      /* 1: 0 = path inputs, i = the i-th task's generated path */
  int solver;                    /* 1: 0 = the task's, 1 = tracking, 2 = adjust */
} Settings;

/* Dynamics: the controller's memory between steps. */
typedef struct {
  long k;                        /* 1: the FMU's time in periods: t = k h */
  pcvcc_memory mem;              /* the step's memory: s (the FMU's local s), the rest */
  double last_successful_time;   /* 1: for fmi2GetRealStatus [s] */
} Dynamics;

/* Outputs: the last internal step's. */
typedef struct {
  double omega[PCVCC_FMU_N_OMEGA]; /* n_omega: commanded velocities [rad/s] */
  double track_err;                /* 1: |r_p - r| [m] */
  int fault;                       /* 1: PCVCC_FAULT_* bits */
  int active[PCVCC_FMU_N_ACTIVE];  /* n_omega: +1 / -1 on the upper / lower bound */
} Outputs;

/* Everything fmi2GetFMUstate saves: plain data, copied whole. */
typedef struct {
  Phase phase;
  Settings set;
  Dynamics dyn;
  Outputs out;
} State;

typedef struct {
  unsigned magic; /* SNAPSHOT_MAGIC */
  State state;
} Snapshot;

/* The serialized FMU state: this layout, byte for byte (same build only). */
typedef struct {
  char tag[32];  /* SERIAL_TAG */
  char guid[48]; /* PCVCC_FMU_GUID */
  State state;
} Serialized;

/* Workspace of one step call: the path, the step's outputs and the work memory. */
typedef struct {
  double r_p[PCVCC_FMU_N_R_P];                   /* 6: path of this step */
  double dr_p[PCVCC_FMU_N_DR_P];                 /* 6 */
  pcvcc_step_out out;                            /* the step's outputs */
  pcvcc_work work;                               /* ports and work memory */
} Workspace;

typedef struct {
  unsigned magic;                     /* INSTANCE_MAGIC while alive */
  fmi2CallbackFunctions cb;           /* the importer's callbacks (copied) */
  char name[128];                     /* instance name (truncated copy) */
  int logging_on;
  int category_on[PCVCC_FMU_N_CATEGORIES];
  State st;
  Workspace ws;
} Instance;

enum { CAT_WARNING, CAT_DISCARD, CAT_ERROR, CAT_EVENTS, CAT_CALLS };

/* ------------------------------------------------------------------------------------------
 * Logging */

static const char *status_category(fmi2Status status) {
  return status == fmi2Warning ? pcvcc_fmu_categories[CAT_WARNING]
         : status == fmi2Discard ? pcvcc_fmu_categories[CAT_DISCARD]
                                 : pcvcc_fmu_categories[CAT_ERROR];
}

/* The logger takes a printf format: the text goes in with every '%' doubled. */
static void emit(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status, const char *category,
                 const char *text) {
  char escaped[2 * MESSAGE_SIZE];
  size_t i, j = 0;
  if (!cb || !cb->logger) return;
  for (i = 0; text[i] && j + 2 < sizeof escaped; ++i) {
    if (text[i] == '%') escaped[j++] = '%';
    escaped[j++] = text[i];
  }
  escaped[j] = '\0';
  cb->logger(cb->componentEnvironment, name, status, category, escaped);
}

/* Warnings, discards and errors are always reported; OK-status messages (events, calls) only
   when logging is on for their category. */
static void logf_(Instance *in, fmi2Status status, int category, const char *fmt, ...) {
  char text[MESSAGE_SIZE];
  va_list ap;
  if (status == fmi2OK && !(in->logging_on && in->category_on[category])) return;
  va_start(ap, fmt);
  vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  emit(&in->cb, in->name, status,
       status == fmi2OK ? pcvcc_fmu_categories[category] : status_category(status), text);
}

#define LOG_ERROR(in, ...) logf_((in), fmi2Error, CAT_ERROR, __VA_ARGS__)

static const char *phase_name(Phase p) {
  switch (p) {
    case INSTANTIATED: return "instantiated";
    case INITIALIZATION: return "initialization mode";
    case STEP_COMPLETE: return "step mode (step complete)";
    case STEP_FAILED: return "step failed (after fmi2Discard)";
    case TERMINATED: return "terminated";
    default: return "error";
  }
}

/* The instance behind c when it may call `fn` now, else NULL (after logging why). */
static Instance *checked(fmi2Component c, const char *fn, unsigned allowed) {
  Instance *in = (Instance *)c;
  if (!in || in->magic != INSTANCE_MAGIC) return NULL; /* nothing to log to */
  if (!((unsigned)in->st.phase & allowed)) {
    const char *hint = in->st.phase == STEP_FAILED && strcmp(fn, "fmi2DoStep") == 0
                           ? ": the last doStep returned fmi2Discard; roll back with fmi2SetFMUstate, or "
                             "call fmi2Terminate or fmi2Reset"
                           : "";
    LOG_ERROR(in, "%s: not allowed in state %s%s", fn, phase_name(in->st.phase), hint);
    return NULL;
  }
  logf_(in, fmi2OK, CAT_CALLS, "%s (state %s)", fn, phase_name(in->st.phase));
  return in;
}

static int null_array(Instance *in, const char *fn, const char *what, const void *ptr, size_t n) {
  if (n > 0 && ptr == NULL) {
    LOG_ERROR(in, "%s: %s is NULL with n = %lu", fn, what, (unsigned long)n);
    return 1;
  }
  return 0;
}

static int null_pointer(Instance *in, const char *fn, const char *what, const void *ptr) {
  if (ptr == NULL) {
    LOG_ERROR(in, "%s: %s is NULL", fn, what);
    return 1;
  }
  return 0;
}

/* ------------------------------------------------------------------------------------------
 * Start values, from the task table (the XML's starts come from the same resolved data) */

static void set_start_values(State *st) {
  const pcvcc_task *task = &pcvcc_tasks[PCVCC_FMU_DEFAULT_TASK - 1];
  memset(st, 0, sizeof *st);
  st->phase = INSTANTIATED;
  memcpy(st->set.q, task->q0, sizeof st->set.q);
  memcpy(st->set.p, task->p[PCVCC_FMU_SCHEME_PCVCC], sizeof st->set.p);
  st->set.seq = 1;
  st->set.task = PCVCC_FMU_DEFAULT_TASK;
  st->set.solver = 0;
}

/* ------------------------------------------------------------------------------------------
 * Creation and life cycle */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
  const char *name = instanceName && instanceName[0] ? instanceName : "?";
  char text[MESSAGE_SIZE];
  Instance *in;
  int i;
  (void)fmuResourceLocation; /* the FMU has no resources */
  (void)visible;
  if (!functions) return NULL; /* no logger to report to */
  if (!instanceName || !instanceName[0]) {
    emit(functions, name, fmi2Error, pcvcc_fmu_categories[CAT_ERROR],
         "fmi2Instantiate: instanceName is NULL or empty");
    return NULL;
  }
  if (fmuType != fmi2CoSimulation) {
    snprintf(text, sizeof text, "fmi2Instantiate: %s offers Co-Simulation only (fmuType %d is not fmi2CoSimulation)",
             PCVCC_FMU_MODEL_IDENTIFIER, (int)fmuType);
    emit(functions, name, fmi2Error, pcvcc_fmu_categories[CAT_ERROR], text);
    return NULL;
  }
  if (!fmuGUID || strcmp(fmuGUID, PCVCC_FMU_GUID) != 0) {
    snprintf(text, sizeof text, "fmi2Instantiate: GUID %s does not match this binary's %s (another build's "
             "modelDescription.xml?)", fmuGUID ? fmuGUID : "(NULL)", PCVCC_FMU_GUID);
    emit(functions, name, fmi2Error, pcvcc_fmu_categories[CAT_ERROR], text);
    return NULL;
  }
  if (!functions->allocateMemory || !functions->freeMemory) {
    emit(functions, name, fmi2Error, pcvcc_fmu_categories[CAT_ERROR],
         "fmi2Instantiate: the callbacks allocateMemory and freeMemory are required");
    return NULL;
  }
  in = (Instance *)functions->allocateMemory(1, sizeof(Instance));
  if (!in) {
    emit(functions, name, fmi2Error, pcvcc_fmu_categories[CAT_ERROR], "fmi2Instantiate: out of memory");
    return NULL;
  }
  memset(in, 0, sizeof *in);
  in->magic = INSTANCE_MAGIC;
  in->cb = *functions;
  strncpy(in->name, instanceName, sizeof in->name - 1);
  in->logging_on = loggingOn ? 1 : 0;
  for (i = 0; i < PCVCC_FMU_N_CATEGORIES; ++i) in->category_on[i] = 1;
  set_start_values(&in->st);
  logf_(in, fmi2OK, CAT_CALLS, "fmi2Instantiate: %s, period %g s", PCVCC_FMU_MODEL_IDENTIFIER, PCVCC_PERIOD);
  return in;
}

void fmi2FreeInstance(fmi2Component c) {
  Instance *in = checked(c, "fmi2FreeInstance", ANY_PHASE);
  fmi2CallbackFreeMemory release;
  if (!in) return;
  release = in->cb.freeMemory;
  in->magic = 0; /* a second free, or a call after it, finds no instance */
  release(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
  Instance *in = checked(c, "fmi2SetDebugLogging", ANY_PHASE);
  int chosen[PCVCC_FMU_N_CATEGORIES];
  size_t i;
  int j;
  if (!in) return fmi2Error;
  if (null_array(in, "fmi2SetDebugLogging", "categories[]", categories, nCategories)) return fmi2Error;
  for (j = 0; j < PCVCC_FMU_N_CATEGORIES; ++j) chosen[j] = nCategories == 0;
  for (i = 0; i < nCategories; ++i) {
    int found = -1;
    for (j = 0; categories[i] && j < PCVCC_FMU_N_CATEGORIES; ++j)
      if (strcmp(categories[i], pcvcc_fmu_categories[j]) == 0) found = j;
    if (found < 0) {
      LOG_ERROR(in, "fmi2SetDebugLogging: unknown log category %s (allowed: logStatusWarning, logStatusDiscard, "
                "logStatusError, logEvents, logCalls)", categories[i] ? categories[i] : "(NULL)");
      return fmi2Error;
    }
    chosen[found] = 1;
  }
  in->logging_on = loggingOn ? 1 : 0;
  for (j = 0; j < PCVCC_FMU_N_CATEGORIES; ++j)
    if (chosen[j]) in->category_on[j] = loggingOn ? 1 : 0;
  return fmi2OK;
}

/* A time that must be a whole number of periods: its period count, or -1 after logging. */
static int whole_periods(Instance *in, const char *fn, const char *what, double t, double tolerance, long *k) {
  double x;
  if (!(fabs(t) <= MAX_STEPS_PER_DO_STEP * PCVCC_PERIOD)) {
    LOG_ERROR(in, "%s: %s = %.17g s is not a finite time within %g periods", fn, what, t, MAX_STEPS_PER_DO_STEP);
    return 0;
  }
  x = t / PCVCC_PERIOD;
  *k = lround(x);
  if (fabs(x - (double)*k) > tolerance) {
    LOG_ERROR(in, "%s: %s = %.17g s is not a whole number of periods h = %g s (%.9f periods)", fn, what, t,
              PCVCC_PERIOD, x);
    return 0;
  }
  return 1;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  Instance *in = checked(c, "fmi2SetupExperiment", INSTANTIATED);
  long k;
  (void)toleranceDefined; /* the step is explicit: no tolerance to honour */
  (void)tolerance;
  (void)stopTimeDefined;
  (void)stopTime;
  if (!in) return fmi2Error;
  if (!whole_periods(in, "fmi2SetupExperiment", "startTime", startTime, PCVCC_FMU_TIME_TOLERANCE, &k))
    return fmi2Error;
  in->st.dyn.k = k;
  in->st.dyn.last_successful_time = (double)k * PCVCC_PERIOD;
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  Instance *in = checked(c, "fmi2EnterInitializationMode", INSTANTIATED);
  if (!in) return fmi2Error;
  in->st.phase = INITIALIZATION;
  return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Instance *in = checked(c, "fmi2ExitInitializationMode", INITIALIZATION);
  if (!in) return fmi2Error;
  /* outputs before the first doStep: at rest, healthy (zeros from the start values) */
  in->st.phase = STEP_COMPLETE;
  return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
  Instance *in = checked(c, "fmi2Terminate", STEP_COMPLETE | STEP_FAILED);
  if (!in) return fmi2Error;
  in->st.phase = TERMINATED;
  return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
  Instance *in = checked(c, "fmi2Reset", ANY_PHASE);
  if (!in) return fmi2Error;
  set_start_values(&in->st);
  return fmi2OK;
}

/* ------------------------------------------------------------------------------------------
 * Variables */

static int real_vr_ok(Instance *in, const char *fn, fmi2ValueReference vr) {
  if (vr >= PCVCC_FMU_N_REAL) {
    LOG_ERROR(in, "%s: no Real variable has value reference %u (0..%d)", fn, (unsigned)vr, PCVCC_FMU_N_REAL - 1);
    return 0;
  }
  return 1;
}

static int integer_vr_ok(Instance *in, const char *fn, fmi2ValueReference vr) {
  if (vr >= PCVCC_FMU_N_INTEGER) {
    LOG_ERROR(in, "%s: no Integer variable has value reference %u (0..%d)", fn, (unsigned)vr,
              PCVCC_FMU_N_INTEGER - 1);
    return 0;
  }
  return 1;
}

/* vr in [VR_KEY, VR_KEY + N_KEY): one unsigned comparison (below the block wraps to large) */
#define IN_BLOCK(vr, KEY) \
  ((unsigned long)(vr) - (unsigned long)PCVCC_FMU_VR_##KEY < (unsigned long)PCVCC_FMU_N_##KEY)

/* The settable Real behind vr, or NULL (inputs and tunable parameters; outputs and s are not). */
static double *real_setting(State *st, fmi2ValueReference vr) {
  if (IN_BLOCK(vr, Q)) return &st->set.q[vr - PCVCC_FMU_VR_Q];
  if (IN_BLOCK(vr, R_P)) return &st->set.r_p[vr - PCVCC_FMU_VR_R_P];
  if (IN_BLOCK(vr, DR_P)) return &st->set.dr_p[vr - PCVCC_FMU_VR_DR_P];
  if (IN_BLOCK(vr, P)) return &st->set.p[vr - PCVCC_FMU_VR_P];
  return NULL;
}

static double real_value(const State *st, fmi2ValueReference vr) {
  if (IN_BLOCK(vr, Q)) return st->set.q[vr - PCVCC_FMU_VR_Q];
  if (IN_BLOCK(vr, R_P)) return st->set.r_p[vr - PCVCC_FMU_VR_R_P];
  if (IN_BLOCK(vr, DR_P)) return st->set.dr_p[vr - PCVCC_FMU_VR_DR_P];
  if (IN_BLOCK(vr, P)) return st->set.p[vr - PCVCC_FMU_VR_P];
  if (IN_BLOCK(vr, OMEGA)) return st->out.omega[vr - PCVCC_FMU_VR_OMEGA];
  if (IN_BLOCK(vr, TRACK_ERR)) return st->out.track_err;
  return st->dyn.mem.s[vr - PCVCC_FMU_VR_S];
}

static int integer_value(const State *st, fmi2ValueReference vr) {
  if (IN_BLOCK(vr, SEQ)) return st->set.seq;
  if (IN_BLOCK(vr, TASK)) return st->set.task;
  if (IN_BLOCK(vr, SOLVER)) return st->set.solver;
  if (IN_BLOCK(vr, FAULT)) return st->out.fault;
  return st->out.active[vr - PCVCC_FMU_VR_ACTIVE];
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  Instance *in = checked(c, "fmi2GetReal", READABLE);
  size_t i;
  if (!in) return fmi2Error;
  if (null_array(in, "fmi2GetReal", "vr[]", vr, nvr) || null_array(in, "fmi2GetReal", "value[]", value, nvr))
    return fmi2Error;
  for (i = 0; i < nvr; ++i)
    if (!real_vr_ok(in, "fmi2GetReal", vr[i])) return fmi2Error;
  for (i = 0; i < nvr; ++i) value[i] = real_value(&in->st, vr[i]);
  return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
  Instance *in = checked(c, "fmi2GetInteger", READABLE);
  size_t i;
  if (!in) return fmi2Error;
  if (null_array(in, "fmi2GetInteger", "vr[]", vr, nvr) || null_array(in, "fmi2GetInteger", "value[]", value, nvr))
    return fmi2Error;
  for (i = 0; i < nvr; ++i)
    if (!integer_vr_ok(in, "fmi2GetInteger", vr[i])) return fmi2Error;
  for (i = 0; i < nvr; ++i) value[i] = integer_value(&in->st, vr[i]);
  return fmi2OK;
}

/* All values are checked before any is stored: a refused call changes nothing. */
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  Instance *in = checked(c, "fmi2SetReal", INSTANTIATED | INITIALIZATION | STEP_COMPLETE);
  fmi2Status status = fmi2OK;
  size_t i;
  if (!in) return fmi2Error;
  if (null_array(in, "fmi2SetReal", "vr[]", vr, nvr) || null_array(in, "fmi2SetReal", "value[]", value, nvr))
    return fmi2Error;
  for (i = 0; i < nvr; ++i) {
    if (!real_vr_ok(in, "fmi2SetReal", vr[i])) return fmi2Error;
    if (!real_setting(&in->st, vr[i])) {
      LOG_ERROR(in, "fmi2SetReal: %s (value reference %u) is an output or internal, not settable",
                pcvcc_fmu_real_names[vr[i]], (unsigned)vr[i]);
      return fmi2Error;
    }
  }
  for (i = 0; i < nvr; ++i) {
    *real_setting(&in->st, vr[i]) = value[i];
    if (!isfinite(value[i])) {
      logf_(in, fmi2Warning, CAT_WARNING, "fmi2SetReal: %s = %g is not finite: a controller step that uses it "
            "stops the robot (omega = 0, fault %d: non-finite input)", pcvcc_fmu_real_names[vr[i]], value[i],
            PCVCC_FAULT_INPUT);
      status = fmi2Warning;
    }
  }
  return status;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
  Instance *in = checked(c, "fmi2SetInteger", INSTANTIATED | INITIALIZATION | STEP_COMPLETE);
  size_t i;
  if (!in) return fmi2Error;
  if (null_array(in, "fmi2SetInteger", "vr[]", vr, nvr) || null_array(in, "fmi2SetInteger", "value[]", value, nvr))
    return fmi2Error;
  for (i = 0; i < nvr; ++i) {
    const fmi2ValueReference r = vr[i];
    if (!integer_vr_ok(in, "fmi2SetInteger", r)) return fmi2Error;
    if (IN_BLOCK(r, FAULT) || IN_BLOCK(r, ACTIVE)) {
      LOG_ERROR(in, "fmi2SetInteger: %s is an output, not settable", pcvcc_fmu_integer_names[r]);
      return fmi2Error;
    }
    if ((IN_BLOCK(r, TASK) || IN_BLOCK(r, SOLVER)) && in->st.phase == STEP_COMPLETE) {
      LOG_ERROR(in, "fmi2SetInteger: %s is a fixed parameter: set it before fmi2ExitInitializationMode",
                pcvcc_fmu_integer_names[r]);
      return fmi2Error;
    }
    if (IN_BLOCK(r, TASK) && (value[i] < 0 || value[i] > PCVCC_N_TASKS)) {
      LOG_ERROR(in, "fmi2SetInteger: task = %d is not a task (allowed: 0 for the r_p, dr_p inputs, 1..%d)",
                (int)value[i], PCVCC_N_TASKS);
      return fmi2Error;
    }
    if (IN_BLOCK(r, SOLVER) && (value[i] < 0 || value[i] >= PCVCC_FMU_N_SOLVER_CHOICES)) {
      LOG_ERROR(in, "fmi2SetInteger: solver = %d is not a solver (allowed: 0 = the task's, 1 = tracking, "
                "2 = adjust)", (int)value[i]);
      return fmi2Error;
    }
  }
  for (i = 0; i < nvr; ++i) {
    if (IN_BLOCK(vr[i], SEQ)) in->st.set.seq = value[i];
    else if (IN_BLOCK(vr[i], TASK)) in->st.set.task = value[i];
    else in->st.set.solver = value[i];
  }
  return fmi2OK;
}

/* The FMU has no Boolean or String variables: any value reference is wrong. */
static fmi2Status no_variables(fmi2Component c, const char *fn, const char *type, unsigned allowed,
                               const fmi2ValueReference vr[], size_t nvr, const void *value) {
  Instance *in = checked(c, fn, allowed);
  if (!in) return fmi2Error;
  if (null_array(in, fn, "vr[]", vr, nvr) || null_array(in, fn, "value[]", value, nvr)) return fmi2Error;
  if (nvr > 0) {
    LOG_ERROR(in, "%s: the FMU has no %s variables (value reference %u)", fn, type, (unsigned)vr[0]);
    return fmi2Error;
  }
  return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
  return no_variables(c, "fmi2GetBoolean", "Boolean", READABLE, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
  return no_variables(c, "fmi2GetString", "String", READABLE, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
  return no_variables(c, "fmi2SetBoolean", "Boolean", INSTANTIATED | INITIALIZATION | STEP_COMPLETE, vr, nvr,
                      value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
  return no_variables(c, "fmi2SetString", "String", INSTANTIATED | INITIALIZATION | STEP_COMPLETE, vr, nvr,
                      (const void *)value);
}

/* ------------------------------------------------------------------------------------------
 * FMU state: get, set, free, serialize */

static Snapshot *snapshot_of(fmi2FMUstate state) {
  Snapshot *snap = (Snapshot *)state;
  return snap && snap->magic == SNAPSHOT_MAGIC ? snap : NULL;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
  Instance *in = checked(c, "fmi2GetFMUstate", ANY_PHASE);
  Snapshot *snap;
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2GetFMUstate", "FMUstate", FMUstate)) return fmi2Error;
  snap = *FMUstate ? snapshot_of(*FMUstate) : NULL;
  if (*FMUstate && !snap) {
    LOG_ERROR(in, "fmi2GetFMUstate: *FMUstate is neither NULL nor a state of this FMU");
    return fmi2Error;
  }
  if (!snap) {
    snap = (Snapshot *)in->cb.allocateMemory(1, sizeof(Snapshot));
    if (!snap) {
      LOG_ERROR(in, "fmi2GetFMUstate: out of memory");
      return fmi2Error;
    }
  }
  snap->magic = SNAPSHOT_MAGIC;
  snap->state = in->st;
  *FMUstate = snap;
  return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
  Instance *in = checked(c, "fmi2SetFMUstate", ANY_PHASE);
  Snapshot *snap;
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2SetFMUstate", "FMUstate", FMUstate)) return fmi2Error;
  snap = snapshot_of(FMUstate);
  if (!snap) {
    LOG_ERROR(in, "fmi2SetFMUstate: not a state of this FMU (freed, or from elsewhere)");
    return fmi2Error;
  }
  in->st = snap->state;
  return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
  Instance *in = checked(c, "fmi2FreeFMUstate", ANY_PHASE);
  Snapshot *snap;
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2FreeFMUstate", "FMUstate", FMUstate)) return fmi2Error;
  if (!*FMUstate) return fmi2OK;
  snap = snapshot_of(*FMUstate);
  if (!snap) {
    LOG_ERROR(in, "fmi2FreeFMUstate: not a state of this FMU (freed twice?)");
    return fmi2Error;
  }
  snap->magic = 0;
  in->cb.freeMemory(snap);
  *FMUstate = NULL;
  return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
  Instance *in = checked(c, "fmi2SerializedFMUstateSize", ANY_PHASE);
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2SerializedFMUstateSize", "size", size)) return fmi2Error;
  if (!snapshot_of(FMUstate)) {
    LOG_ERROR(in, "fmi2SerializedFMUstateSize: FMUstate is not a state of this FMU");
    return fmi2Error;
  }
  *size = sizeof(Serialized);
  return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
  Instance *in = checked(c, "fmi2SerializeFMUstate", ANY_PHASE);
  Snapshot *snap;
  Serialized ser;
  if (!in) return fmi2Error;
  snap = snapshot_of(FMUstate);
  if (!snap) {
    LOG_ERROR(in, "fmi2SerializeFMUstate: FMUstate is not a state of this FMU");
    return fmi2Error;
  }
  if (null_array(in, "fmi2SerializeFMUstate", "serializedState[]", serializedState, size)) return fmi2Error;
  if (size != sizeof(Serialized)) {
    LOG_ERROR(in, "fmi2SerializeFMUstate: size is %lu, the state needs %lu bytes", (unsigned long)size,
              (unsigned long)sizeof(Serialized));
    return fmi2Error;
  }
  memset(&ser, 0, sizeof ser);
  strncpy(ser.tag, SERIAL_TAG, sizeof ser.tag - 1);
  strncpy(ser.guid, PCVCC_FMU_GUID, sizeof ser.guid - 1);
  ser.state = snap->state;
  memcpy(serializedState, &ser, sizeof ser);
  return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
  Instance *in = checked(c, "fmi2DeSerializeFMUstate", ANY_PHASE);
  Serialized ser;
  Snapshot *snap;
  unsigned phase;
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2DeSerializeFMUstate", "FMUstate", FMUstate) ||
      null_array(in, "fmi2DeSerializeFMUstate", "serializedState[]", serializedState, size))
    return fmi2Error;
  if (size != sizeof(Serialized)) {
    LOG_ERROR(in, "fmi2DeSerializeFMUstate: size is %lu, a state of this FMU has %lu bytes", (unsigned long)size,
              (unsigned long)sizeof(Serialized));
    return fmi2Error;
  }
  memcpy(&ser, serializedState, sizeof ser);
  ser.tag[sizeof ser.tag - 1] = '\0';
  ser.guid[sizeof ser.guid - 1] = '\0';
  phase = (unsigned)ser.state.phase;
  if (strcmp(ser.tag, SERIAL_TAG) != 0 || strcmp(ser.guid, PCVCC_FMU_GUID) != 0 || !(phase & ANY_PHASE) ||
      (phase & (phase - 1u)) != 0) {
    LOG_ERROR(in, "fmi2DeSerializeFMUstate: the bytes are not a serialized state of this FMU (GUID %s)",
              PCVCC_FMU_GUID);
    return fmi2Error;
  }
  snap = *FMUstate ? snapshot_of(*FMUstate) : NULL;
  if (*FMUstate && !snap) {
    LOG_ERROR(in, "fmi2DeSerializeFMUstate: *FMUstate is neither NULL nor a state of this FMU");
    return fmi2Error;
  }
  if (!snap) {
    snap = (Snapshot *)in->cb.allocateMemory(1, sizeof(Snapshot));
    if (!snap) {
      LOG_ERROR(in, "fmi2DeSerializeFMUstate: out of memory");
      return fmi2Error;
    }
  }
  snap->magic = SNAPSHOT_MAGIC;
  snap->state = ser.state;
  *FMUstate = snap;
  return fmi2OK;
}

/* ------------------------------------------------------------------------------------------
 * Not offered (see modelDescription.xml's capability flags) */

static fmi2Status unsupported(fmi2Component c, const char *fn, const char *why) {
  Instance *in = checked(c, fn, ANY_PHASE);
  if (!in) return fmi2Error;
  LOG_ERROR(in, "%s: not supported (%s)", fn, why);
  return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
  (void)vUnknown_ref;
  (void)nUnknown;
  (void)vKnown_ref;
  (void)nKnown;
  (void)dvKnown;
  (void)dvUnknown;
  return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  (void)vr;
  (void)nvr;
  (void)order;
  (void)value;
  return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false: inputs are held");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
  (void)vr;
  (void)nvr;
  (void)order;
  (void)value;
  return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
  return unsupported(c, "fmi2CancelStep", "canRunAsynchronuously is false: doStep never returns fmi2Pending");
}

/* ------------------------------------------------------------------------------------------
 * Stepping */

/* One controller step at period k_step, its command held for `hold` periods, with the held
 * settings; 0 or the generated code's status. */
static int control(Instance *in, long k_step, long hold) {
  State *st = &in->st;
  Workspace *ws = &in->ws;
  const int solver = st->set.solver == 1 ? PCVCC_FMU_SOLVER_TRACKING
                     : st->set.solver == 2 ? PCVCC_FMU_SOLVER_ADJUST
                     : st->set.task > 0 ? pcvcc_tasks[st->set.task - 1].solver
                                        : PCVCC_FMU_SOLVER_TRACKING;
  pcvcc_step_in step;
  int rc, i;
  step.t = (double)k_step * PCVCC_PERIOD; /* the harness's t */
  if (st->set.task > 0) {
    rc = pcvcc_path_at(pcvcc_tasks[st->set.task - 1].path, step.t, ws->r_p, ws->dr_p, &ws->work);
    if (rc) return rc;
  } else {
    memcpy(ws->r_p, st->set.r_p, sizeof ws->r_p);
    memcpy(ws->dr_p, st->set.dr_p, sizeof ws->dr_p);
  }
  step.q = st->set.q;
  step.r_p = ws->r_p;
  step.dr_p = ws->dr_p;
  step.p = st->set.p;
  step.seq = (double)st->set.seq; /* the step tells a fresh measurement by its changed seq */
  step.hold = (double)hold;
  rc = pcvcc_step(pcvcc_step_functions[solver], &step, &st->dyn.mem, &st->dyn.mem, &ws->out, &ws->work);
  if (rc) return rc;
  memcpy(st->out.omega, ws->out.omega, sizeof st->out.omega);
  st->out.track_err = ws->out.track_err;
  st->out.fault = (int)ws->out.fault;
  for (i = 0; i < PCVCC_FMU_N_ACTIVE; ++i) st->out.active[i] = (int)ws->out.active[i];
  return 0;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  Instance *in = checked(c, "fmi2DoStep", STEP_COMPLETE);
  State *st;
  long n, k_now;
  int previous, rc;
  char words[160];
  (void)noSetFMUStatePriorToCurrentPoint; /* states are full copies: nothing to release */
  if (!in) return fmi2Error;
  st = &in->st;
  if (!(communicationStepSize > 0.0)) {
    LOG_ERROR(in, "fmi2DoStep: communicationStepSize = %.17g s must be > 0 (a whole number of periods h = %g s)",
              communicationStepSize, PCVCC_PERIOD);
    return fmi2Error;
  }
  if (!whole_periods(in, "fmi2DoStep", "communicationStepSize", communicationStepSize, PCVCC_FMU_STEP_TOLERANCE,
                     &n))
    return fmi2Error;
  if (n < 1) {
    LOG_ERROR(in, "fmi2DoStep: communicationStepSize = %.17g s is less than one period h = %g s",
              communicationStepSize, PCVCC_PERIOD);
    return fmi2Error;
  }
  if (!whole_periods(in, "fmi2DoStep", "currentCommunicationPoint", currentCommunicationPoint,
                     PCVCC_FMU_TIME_TOLERANCE, &k_now))
    return fmi2Error;
  if (k_now != st->dyn.k) {
    LOG_ERROR(in, "fmi2DoStep: currentCommunicationPoint = %.17g s is not the FMU's time %.17g s (the end of the "
              "previous step)", currentCommunicationPoint, (double)st->dyn.k * PCVCC_PERIOD);
    return fmi2Error;
  }
  previous = st->out.fault;
  /* the master holds this doStep's outputs over its n periods: one controller step, told so */
  rc = control(in, st->dyn.k, n);
  if (rc) {
    st->phase = ERROR_STATE;
    LOG_ERROR(in, "fmi2DoStep: the generated step returned %d at t = %.17g s", rc, (double)st->dyn.k * PCVCC_PERIOD);
    return fmi2Error;
  }
  if (st->out.fault != previous) {
    pcvcc_fault_words(st->out.fault, words, sizeof words);
    logf_(in, fmi2OK, CAT_EVENTS, "t = %.6f s: fault code %d (was %d): %s", (double)st->dyn.k * PCVCC_PERIOD,
          st->out.fault, previous, words);
  }
  if (st->out.fault & PCVCC_FAULT_STOPPING) {
    const double t_stop = (double)st->dyn.k * PCVCC_PERIOD;
    st->dyn.last_successful_time = t_stop;
    st->dyn.k += n;
    st->phase = STEP_FAILED;
    pcvcc_fault_words(st->out.fault, words, sizeof words);
    logf_(in, fmi2Discard, CAT_DISCARD, "fmi2DoStep: fault code %d (%s) from t = %.6f s: the robot is stopped "
          "(omega = 0; the outputs are valid). Roll back with fmi2SetFMUstate, or terminate", st->out.fault, words,
          t_stop);
    return fmi2Discard;
  }
  st->dyn.k += n;
  st->dyn.last_successful_time = (double)st->dyn.k * PCVCC_PERIOD;
  return fmi2OK;
}

/* ------------------------------------------------------------------------------------------
 * Status of the slave */

#define STATUS_PHASES (STEP_COMPLETE | STEP_FAILED | TERMINATED)

static fmi2Status no_status(Instance *in, const char *fn, int kind) {
  logf_(in, fmi2Discard, CAT_DISCARD, "%s: status kind %d is not provided (doStep never returns fmi2Pending)", fn,
        kind);
  return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
  Instance *in = checked(c, "fmi2GetStatus", STATUS_PHASES);
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2GetStatus", "value", value)) return fmi2Error;
  return no_status(in, "fmi2GetStatus", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
  Instance *in = checked(c, "fmi2GetRealStatus", STATUS_PHASES);
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2GetRealStatus", "value", value)) return fmi2Error;
  if (s != fmi2LastSuccessfulTime) return no_status(in, "fmi2GetRealStatus", (int)s);
  *value = in->st.dyn.last_successful_time;
  return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
  Instance *in = checked(c, "fmi2GetIntegerStatus", STATUS_PHASES);
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2GetIntegerStatus", "value", value)) return fmi2Error;
  return no_status(in, "fmi2GetIntegerStatus", (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
  Instance *in = checked(c, "fmi2GetBooleanStatus", STATUS_PHASES);
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2GetBooleanStatus", "value", value)) return fmi2Error;
  if (s != fmi2Terminated) return no_status(in, "fmi2GetBooleanStatus", (int)s);
  *value = fmi2False; /* the controller never asks to end the simulation */
  return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
  Instance *in = checked(c, "fmi2GetStringStatus", STATUS_PHASES);
  if (!in) return fmi2Error;
  if (null_pointer(in, "fmi2GetStringStatus", "value", value)) return fmi2Error;
  return no_status(in, "fmi2GetStringStatus", (int)s);
}
