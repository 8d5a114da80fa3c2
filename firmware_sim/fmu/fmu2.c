/* FMI 2.0 Co-Simulation wrapper of one generated model: the controller step as an FMU.
 *
 * A thin adapter: the semantics (sample instants, seq arming, stopping faults, logging,
 * variables) are the core's, pcvcc_fmu.h, which the FMI 3.0 wrapper (fmu3.c) shares. This file
 * maps the FMI 2.0 calls onto it: the instance with the importer's callbacks (memory comes from
 * allocateMemory / freeMemory), the printf-style logger, Integer access to Integer and
 * Enumeration variables, and the status functions a master reads after fmi2Discard (FMI 2.0
 * 4.2.3): fmi2Terminated and fmi2LastSuccessfulTime.
 *
 * Every entry point checks the instance (NULL or not one of ours: fmi2Error, nothing to log to),
 * the state it may be called in, NULL arrays and value references, and reports through the
 * logger callback. The FMI headers come from the importer's tool (fmpy ships them; `pcvcc fmu`
 * takes them from there).
 */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_core.h"

PCVCC_STATIC_ASSERT(fmi_version, PCVCC_FMU_FMI_VERSION == 2);
PCVCC_STATIC_ASSERT(statuses_match, (int)fmi2OK == FMU_OK && (int)fmi2Warning == FMU_WARNING &&
                    (int)fmi2Discard == FMU_DISCARD && (int)fmi2Error == FMU_ERROR);
PCVCC_STATIC_ASSERT(value_references, sizeof(fmi2ValueReference) == sizeof(unsigned int));

#define INSTANCE_MAGIC 0x50435643u /* "PCVC": a live instance */

typedef struct {
  unsigned magic;            /* INSTANCE_MAGIC while alive */
  fmi2CallbackFunctions cb;  /* the importer's callbacks (copied) */
  fmu_core core;
} Instance;

/* The logger takes a printf format: the text goes in with every '%' doubled. */
static void emit2(const fmi2CallbackFunctions *cb, const char *name, fmu_status status, const char *category,
                  const char *text) {
  char escaped[2 * FMU_MESSAGE_SIZE];
  size_t i, j = 0;
  if (!cb || !cb->logger) return;
  for (i = 0; text[i] && j + 2 < sizeof escaped; ++i) {
    if (text[i] == '%') escaped[j++] = '%';
    escaped[j++] = text[i];
  }
  escaped[j] = '\0';
  cb->logger(cb->componentEnvironment, name, (fmi2Status)status, category, escaped);
}

static void emit(void *env, const char *name, fmu_status status, const char *category, const char *text) {
  emit2((const fmi2CallbackFunctions *)env, name, status, category, text);
}

/* The instance behind c when it may call `fn` now, else NULL (after logging why). */
static Instance *checked(fmi2Component c, const char *fn, unsigned phases) {
  Instance *in = (Instance *)c;
  if (!in || in->magic != INSTANCE_MAGIC) return NULL; /* nothing to log to */
  return fmu_allowed(&in->core, fn, phases) ? in : NULL;
}

/* The states in which each call is allowed (FMI 2.0 4.2.4, the calling sequence of a Co-Simulation slave): one
 * mask of fmu_phase bits per function, looked up by name. CHECKED(c, F) refuses (logging why) a
 * call made in another state; the calls this FMU does not offer are refused in every state
 * (unsupported). */
#define STATUS_PHASES (FMU_STEP_MODE | FMU_STEP_FAILED | FMU_TERMINATED)
#define ALLOWED_fmi2FreeInstance             FMU_ANY_PHASE
#define ALLOWED_fmi2SetDebugLogging          FMU_ANY_PHASE
#define ALLOWED_fmi2SetupExperiment          FMU_INSTANTIATED
#define ALLOWED_fmi2EnterInitializationMode  FMU_INSTANTIATED
#define ALLOWED_fmi2ExitInitializationMode   FMU_INITIALIZATION
#define ALLOWED_fmi2Terminate                (FMU_STEP_MODE | FMU_STEP_FAILED)
#define ALLOWED_fmi2Reset                    FMU_ANY_PHASE
#define ALLOWED_fmi2GetReal                  FMU_READABLE
#define ALLOWED_fmi2GetInteger               FMU_READABLE
#define ALLOWED_fmi2SetReal                  FMU_SETTABLE
#define ALLOWED_fmi2SetInteger               FMU_SETTABLE
#define ALLOWED_fmi2GetFMUstate              FMU_ANY_PHASE
#define ALLOWED_fmi2SetFMUstate              FMU_ANY_PHASE
#define ALLOWED_fmi2FreeFMUstate             FMU_ANY_PHASE
#define ALLOWED_fmi2SerializedFMUstateSize   FMU_ANY_PHASE
#define ALLOWED_fmi2SerializeFMUstate        FMU_ANY_PHASE
#define ALLOWED_fmi2DeSerializeFMUstate      FMU_ANY_PHASE
#define ALLOWED_fmi2DoStep                   FMU_STEP_MODE
#define ALLOWED_fmi2GetStatus                STATUS_PHASES
#define ALLOWED_fmi2GetRealStatus            STATUS_PHASES
#define ALLOWED_fmi2GetIntegerStatus         STATUS_PHASES
#define ALLOWED_fmi2GetBooleanStatus         STATUS_PHASES
#define ALLOWED_fmi2GetStringStatus          STATUS_PHASES
#define CHECKED(c, F) checked((c), #F, ALLOWED_##F)

/* ------------------------------------------------------------------------------------------
 * Creation and life cycle */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

/* FMU states on the importer's heap (its calloc-like allocateMemory) */
static void *heap_alloc(void *env, size_t bytes) {
  return ((const fmi2CallbackFunctions *)env)->allocateMemory(1, bytes);
}

static void heap_free(void *env, void *block) { ((const fmi2CallbackFunctions *)env)->freeMemory(block); }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
  const char *name = instanceName && instanceName[0] ? instanceName : "?";
  const char *error = pcvcc_fmu_categories[PCVCC_FMU_CAT_ERROR];
  char text[FMU_MESSAGE_SIZE];
  const fmi2CallbackFunctions *report = loggingOn ? functions : NULL; /* without loggingOn: no logging at all */
  Instance *in;
  UNUSED(fmuResourceLocation); /* the FMU has no resources */
  UNUSED(visible);
  if (!functions) return NULL; /* no logger to report to */
  if (!instanceName || !instanceName[0]) {
    emit2(report, name, FMU_ERROR, error, "fmi2Instantiate: instanceName is NULL or empty");
    return NULL;
  }
  if (fmuType != fmi2CoSimulation) {
    snprintf(text, sizeof text, "fmi2Instantiate: %s offers Co-Simulation only (fmuType %d is not fmi2CoSimulation)",
             PCVCC_FMU_MODEL_IDENTIFIER, (int)fmuType);
    emit2(report, name, FMU_ERROR, error, text);
    return NULL;
  }
  if (!fmuGUID || strcmp(fmuGUID, PCVCC_FMU_GUID) != 0) {
    snprintf(text, sizeof text, "fmi2Instantiate: GUID %s does not match this binary's %s (another build's "
             "modelDescription.xml?)", fmuGUID ? fmuGUID : "(NULL)", PCVCC_FMU_GUID);
    emit2(report, name, FMU_ERROR, error, text);
    return NULL;
  }
  if (!functions->allocateMemory || !functions->freeMemory) {
    emit2(report, name, FMU_ERROR, error, "fmi2Instantiate: the callbacks allocateMemory and freeMemory are "
          "required");
    return NULL;
  }
  in = (Instance *)functions->allocateMemory(1, sizeof(Instance));
  if (!in) {
    emit2(report, name, FMU_ERROR, error, "fmi2Instantiate: out of memory");
    return NULL;
  }
  memset(in, 0, sizeof *in);
  in->magic = INSTANCE_MAGIC;
  in->cb = *functions;
  fmu_init(&in->core, instanceName, loggingOn ? 1 : 0, emit, heap_alloc, heap_free, &in->cb);
  fmu_log(&in->core, FMU_OK, PCVCC_FMU_CAT_CALLS, "fmi2Instantiate: %s, period %g s", PCVCC_FMU_MODEL_IDENTIFIER,
          PCVCC_PERIOD);
  return in;
}

void fmi2FreeInstance(fmi2Component c) {
  Instance *in = CHECKED(c, fmi2FreeInstance);
  fmi2CallbackFreeMemory release;
  if (!in) return;
  release = in->cb.freeMemory;
  in->magic = 0; /* a second free, or a call after it, finds no instance */
  release(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
  Instance *in = CHECKED(c, fmi2SetDebugLogging);
  if (!in) return fmi2Error;
  return (fmi2Status)fmu_set_debug_logging(&in->core, "fmi2SetDebugLogging", loggingOn ? 1 : 0, nCategories,
                                           categories);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  Instance *in = CHECKED(c, fmi2SetupExperiment);
  UNUSED(toleranceDefined); /* the step is explicit: no tolerance to honour */
  UNUSED(tolerance);
  UNUSED(stopTimeDefined); /* the controller runs until the master stops stepping it */
  UNUSED(stopTime);
  if (!in) return fmi2Error;
  return (fmi2Status)fmu_setup(&in->core, "fmi2SetupExperiment", startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  Instance *in = CHECKED(c, fmi2EnterInitializationMode);
  if (!in) return fmi2Error;
  in->core.st.phase = FMU_INITIALIZATION;
  return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Instance *in = CHECKED(c, fmi2ExitInitializationMode);
  if (!in) return fmi2Error;
  return (fmi2Status)fmu_exit_initialization(&in->core, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c) {
  Instance *in = CHECKED(c, fmi2Terminate);
  if (!in) return fmi2Error;
  in->core.st.phase = FMU_TERMINATED;
  return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
  Instance *in = CHECKED(c, fmi2Reset);
  if (!in) return fmi2Error;
  fmu_reset(&in->core);
  return fmi2OK;
}

/* ------------------------------------------------------------------------------------------
 * Variables: Real, and Integer for the Integer and Enumeration variables */

#define INTEGER_TYPES ((1u << FMU_T_INTEGER) | (1u << FMU_T_ENUMERATION))

static void store_integer(void *values, size_t i, long long v) { ((fmi2Integer *)values)[i] = (fmi2Integer)v; }

static long long load_integer(const void *values, size_t i) { return ((const fmi2Integer *)values)[i]; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  Instance *in = CHECKED(c, fmi2GetReal);
  if (!in) return fmi2Error;
  return (fmi2Status)fmu_get_reals(&in->core, "fmi2GetReal", vr, nvr, value, nvr);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
  Instance *in = CHECKED(c, fmi2GetInteger);
  if (!in) return fmi2Error;
  return (fmi2Status)fmu_get_integers(&in->core, "fmi2GetInteger", INTEGER_TYPES, vr, nvr, value, nvr,
                                      store_integer);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  Instance *in = CHECKED(c, fmi2SetReal);
  if (!in) return fmi2Error;
  return (fmi2Status)fmu_set_reals(&in->core, "fmi2SetReal", vr, nvr, value, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
  Instance *in = CHECKED(c, fmi2SetInteger);
  if (!in) return fmi2Error;
  return (fmi2Status)fmu_set_integers(&in->core, "fmi2SetInteger", INTEGER_TYPES, vr, nvr, value, nvr,
                                      load_integer);
}

/* The FMU has no Boolean or String variables: any value reference is wrong. */
static fmi2Status none(fmi2Component c, const char *fn, const char *type, unsigned phases,
                       const fmi2ValueReference vr[], size_t nvr, const void *value) {
  Instance *in = (Instance *)c;
  if (!in || in->magic != INSTANCE_MAGIC) return fmi2Error;
  return (fmi2Status)fmu_no_variables(&in->core, fn, type, phases, vr, nvr, value, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
  return none(c, "fmi2GetBoolean", "Boolean", FMU_READABLE, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
  return none(c, "fmi2GetString", "String", FMU_READABLE, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
  return none(c, "fmi2SetBoolean", "Boolean", FMU_SETTABLE, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
  return none(c, "fmi2SetString", "String", FMU_SETTABLE, vr, nvr, (const void *)value);
}

/* ------------------------------------------------------------------------------------------
 * FMU state: get, set, free, serialize */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
  Instance *in = CHECKED(c, fmi2GetFMUstate);
  return in ? (fmi2Status)fmu_get_state(&in->core, "fmi2GetFMUstate", "FMUstate", FMUstate) : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
  Instance *in = CHECKED(c, fmi2SetFMUstate);
  return in ? (fmi2Status)fmu_set_state(&in->core, "fmi2SetFMUstate", "FMUstate", FMUstate) : fmi2Error;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
  Instance *in = CHECKED(c, fmi2FreeFMUstate);
  return in ? (fmi2Status)fmu_free_state(&in->core, "fmi2FreeFMUstate", "FMUstate", FMUstate) : fmi2Error;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
  Instance *in = CHECKED(c, fmi2SerializedFMUstateSize);
  return in ? (fmi2Status)fmu_state_size(&in->core, "fmi2SerializedFMUstateSize", "FMUstate", FMUstate, size)
            : fmi2Error;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
  Instance *in = CHECKED(c, fmi2SerializeFMUstate);
  return in ? (fmi2Status)fmu_serialize_state(&in->core, "fmi2SerializeFMUstate", "FMUstate", FMUstate,
                                              (unsigned char *)serializedState, size)
            : fmi2Error;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
  Instance *in = CHECKED(c, fmi2DeSerializeFMUstate);
  return in ? (fmi2Status)fmu_deserialize_state(&in->core, "fmi2DeSerializeFMUstate", "FMUstate",
                                                (const unsigned char *)serializedState, size, FMUstate)
            : fmi2Error;
}

/* ------------------------------------------------------------------------------------------
 * Not offered (see modelDescription.xml's capability flags) */

static fmi2Status unsupported(fmi2Component c, const char *fn, const char *why) {
  Instance *in = checked(c, fn, FMU_ANY_PHASE);
  if (!in) return fmi2Error;
  FMU_ERROR_LOG(&in->core, "%s: not supported (%s)", fn, why);
  return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
  UNUSED(vUnknown_ref);
  UNUSED(nUnknown);
  UNUSED(vKnown_ref);
  UNUSED(nKnown);
  UNUSED(dvKnown);
  UNUSED(dvUnknown);
  return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  UNUSED(vr);
  UNUSED(nvr);
  UNUSED(order);
  UNUSED(value);
  return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false: inputs are held");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
  UNUSED(vr);
  UNUSED(nvr);
  UNUSED(order);
  UNUSED(value);
  return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2CancelStep(fmi2Component c) {
  return unsupported(c, "fmi2CancelStep", "canRunAsynchronuously is false: doStep never returns fmi2Pending");
}

/* ------------------------------------------------------------------------------------------
 * Stepping and the slave's status */

/* The controller steps at its sample instants inside [t_c, t_c + H) (pcvcc_fmu.h). A run ended by
 * a stopping fault (on_fault = end) returns fmi2Discard: the instance is then in "step failed",
 * fmi2Terminated is true and fmi2LastSuccessfulTime the fault's instant (FMI 2.0 4.2.3). */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  Instance *in = CHECKED(c, fmi2DoStep);
  fmu_step_result result;
  fmu_status status;
  UNUSED(noSetFMUStatePriorToCurrentPoint); /* states are full copies: nothing to release */
  if (!in) return fmi2Error;
  status = fmu_do_step(&in->core, "fmi2DoStep", currentCommunicationPoint, communicationStepSize, FMU_DISCARD, 1,
                       &result);
  if (result.terminate) in->core.st.phase = FMU_STEP_FAILED;
  return (fmi2Status)status;
}

static fmi2Status no_status(Instance *in, const char *fn, int kind) {
  fmu_log(&in->core, FMU_DISCARD, PCVCC_FMU_CAT_DISCARD, "%s: status kind %d is not provided (doStep never "
          "returns fmi2Pending)", fn, kind);
  return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
  Instance *in = CHECKED(c, fmi2GetStatus);
  if (!in) return fmi2Error;
  if (fmu_null_pointer(&in->core, "fmi2GetStatus", "value", value)) return fmi2Error;
  return no_status(in, "fmi2GetStatus", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
  Instance *in = CHECKED(c, fmi2GetRealStatus);
  if (!in) return fmi2Error;
  if (fmu_null_pointer(&in->core, "fmi2GetRealStatus", "value", value)) return fmi2Error;
  if (s != fmi2LastSuccessfulTime) return no_status(in, "fmi2GetRealStatus", (int)s);
  *value = in->core.st.dyn.time; /* where the last doStep ended, or the instant the run ended */
  return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
  Instance *in = CHECKED(c, fmi2GetIntegerStatus);
  if (!in) return fmi2Error;
  if (fmu_null_pointer(&in->core, "fmi2GetIntegerStatus", "value", value)) return fmi2Error;
  return no_status(in, "fmi2GetIntegerStatus", (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
  Instance *in = CHECKED(c, fmi2GetBooleanStatus);
  if (!in) return fmi2Error;
  if (fmu_null_pointer(&in->core, "fmi2GetBooleanStatus", "value", value)) return fmi2Error;
  if (s != fmi2Terminated) return no_status(in, "fmi2GetBooleanStatus", (int)s);
  *value = in->core.st.dyn.ended ? fmi2True : fmi2False; /* the FMU asks to end the run after a fault */
  return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
  Instance *in = CHECKED(c, fmi2GetStringStatus);
  if (!in) return fmi2Error;
  if (fmu_null_pointer(&in->core, "fmi2GetStringStatus", "value", value)) return fmi2Error;
  return no_status(in, "fmi2GetStringStatus", (int)s);
}
