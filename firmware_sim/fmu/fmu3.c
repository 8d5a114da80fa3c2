/* FMI 3.0 Co-Simulation wrapper of one generated model: the same controller and the same core as
 * the FMI 2.0 wrapper (fmu2.c), pcvcc_fmu.h, which holds the semantics (sample instants, seq
 * arming, stopping faults, logging, variables).
 *
 * What differs from FMI 2.0 and lives here: instantiation without memory callbacks (calloc and
 * free), the logMessage callback, start time given in fmi3EnterInitializationMode, arrays (a value
 * reference may stand for several values, the core counts them), Int32 access to Integers and
 * Int64 to Enumerations (FMI 3.0 2.2.7.2), and fmi3DoStep's out arguments: a run ended by a
 * stopping fault (on_fault = end) returns fmi3OK with terminateSimulation, and returns early at
 * the fault's instant when the importer allowed early return (FMI 3.0 4.2.1). The FMU offers no
 * Event Mode, clocks, derivatives or intermediate updates; the standard asks for every function
 * of fmi3Functions.h all the same (FMI 3.0 2.5), so those are stubs that log and return
 * fmi3Error.
 *
 * The FMI 3.0 headers come from the importer's tool (fmpy ships them; `pcvcc fmu --fmi 3` takes
 * them from there).
 */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_core.h"

PCVCC_STATIC_ASSERT(fmi_version, PCVCC_FMU_FMI_VERSION == 3);
PCVCC_STATIC_ASSERT(statuses_match, (int)fmi3OK == FMU_OK && (int)fmi3Warning == FMU_WARNING &&
                    (int)fmi3Discard == FMU_DISCARD && (int)fmi3Error == FMU_ERROR);
PCVCC_STATIC_ASSERT(value_references, sizeof(fmi3ValueReference) == sizeof(unsigned int));

#define INSTANCE_MAGIC 0x50435633u /* "PCV3": a live instance */

typedef struct {
  unsigned magic;                   /* INSTANCE_MAGIC while alive */
  fmi3LogMessageCallback log;       /* the importer's logger */
  fmi3InstanceEnvironment env;      /* passed back to it */
  int early_return_allowed;         /* fmi3InstantiateCoSimulation's earlyReturnAllowed */
  fmu_core core;
} Instance;

static void emit(void *env, const char *name, fmu_status status, const char *category, const char *text) {
  const Instance *in = (const Instance *)env;
  UNUSED(name); /* FMI 3.0's logger knows its instance by its environment */
  if (in->log) in->log(in->env, (fmi3Status)status, category, text);
}

static Instance *checked(fmi3Instance instance, const char *fn, unsigned phases) {
  Instance *in = (Instance *)instance;
  if (!in || in->magic != INSTANCE_MAGIC) return NULL; /* nothing to log to */
  return fmu_allowed(&in->core, fn, phases) ? in : NULL;
}

/* The states in which each call is allowed (FMI 3.0 4.2, the state machine of Co-Simulation): one
 * mask of fmu_phase bits per function, looked up by name. CHECKED(c, F) refuses (logging why) a
 * call made in another state; the calls this FMU does not offer are refused in every state
 * (unsupported). */
#define ALLOWED_fmi3FreeInstance             FMU_ANY_PHASE
#define ALLOWED_fmi3SetDebugLogging          FMU_ANY_PHASE
#define ALLOWED_fmi3EnterInitializationMode  FMU_INSTANTIATED
#define ALLOWED_fmi3ExitInitializationMode   FMU_INITIALIZATION
#define ALLOWED_fmi3Terminate                FMU_STEP_MODE
#define ALLOWED_fmi3Reset                    FMU_ANY_PHASE
#define ALLOWED_fmi3GetFloat64               FMU_READABLE
#define ALLOWED_fmi3SetFloat64               FMU_SETTABLE
#define ALLOWED_fmi3GetInt32                 FMU_READABLE
#define ALLOWED_fmi3SetInt32                 FMU_SETTABLE
#define ALLOWED_fmi3GetInt64                 FMU_READABLE
#define ALLOWED_fmi3SetInt64                 FMU_SETTABLE
#define ALLOWED_fmi3GetFMUState              FMU_ANY_PHASE
#define ALLOWED_fmi3SetFMUState              FMU_ANY_PHASE
#define ALLOWED_fmi3FreeFMUState             FMU_ANY_PHASE
#define ALLOWED_fmi3SerializedFMUStateSize   FMU_ANY_PHASE
#define ALLOWED_fmi3SerializeFMUState        FMU_ANY_PHASE
#define ALLOWED_fmi3DeserializeFMUState      FMU_ANY_PHASE
#define ALLOWED_fmi3DoStep                   FMU_STEP_MODE
#define CHECKED(c, F) checked((c), #F, ALLOWED_##F)

static fmi3Status unsupported(fmi3Instance instance, const char *fn, const char *why) {
  Instance *in = checked(instance, fn, FMU_ANY_PHASE);
  if (!in) return fmi3Error;
  FMU_ERROR_LOG(&in->core, "%s: not supported (%s)", fn, why);
  return fmi3Error;
}

#define NO_EVENT_MODE "the FMU has no Event Mode (hasEventMode is false)"
#define NO_CLOCKS "the FMU has no clocks"
#define CS_ONLY "the FMU offers Co-Simulation only"

/* ------------------------------------------------------------------------------------------
 * Creation and life cycle */

const char *fmi3GetVersion(void) { return fmi3Version; }

/* FMU states on the C heap: FMI 3.0 has no memory callbacks */
static void *heap_alloc(void *env, size_t bytes) {
  UNUSED(env);
  return calloc(1, bytes);
}

static void heap_free(void *env, void *block) {
  UNUSED(env);
  free(block);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
  const char *error = pcvcc_fmu_categories[PCVCC_FMU_CAT_ERROR];
  const fmi3LogMessageCallback report = loggingOn ? logMessage : NULL; /* without loggingOn: no logging at all */
  Instance *in;
  UNUSED(resourcePath); /* the FMU has no resources */
  UNUSED(visible);
  UNUSED(requiredIntermediateVariables); /* providesIntermediateUpdate is false: never called back */
  UNUSED(nRequiredIntermediateVariables);
  UNUSED(intermediateUpdate);
  if (!instanceName || !instanceName[0]) {
    if (report) report(instanceEnvironment, fmi3Error, error, "fmi3InstantiateCoSimulation: instanceName is "
                               "NULL or empty");
    return NULL;
  }
  if (!instantiationToken || strcmp(instantiationToken, PCVCC_FMU_GUID) != 0) {
    if (report) report(instanceEnvironment, fmi3Error, error, "fmi3InstantiateCoSimulation: the "
                               "instantiationToken does not match this binary's " PCVCC_FMU_GUID " (another build's "
                               "modelDescription.xml?)");
    return NULL;
  }
  if (eventModeUsed) {
    if (report) report(instanceEnvironment, fmi3Error, error, "fmi3InstantiateCoSimulation: eventModeUsed "
                               "is true, but " NO_EVENT_MODE);
    return NULL;
  }
  in = (Instance *)calloc(1, sizeof(Instance));
  if (!in) {
    if (report) report(instanceEnvironment, fmi3Error, error, "fmi3InstantiateCoSimulation: out of memory");
    return NULL;
  }
  in->magic = INSTANCE_MAGIC;
  in->log = logMessage;
  in->env = instanceEnvironment;
  in->early_return_allowed = earlyReturnAllowed ? 1 : 0;
  fmu_init(&in->core, instanceName, loggingOn ? 1 : 0, emit, heap_alloc, heap_free, in);
  fmu_log(&in->core, FMU_OK, PCVCC_FMU_CAT_CALLS, "fmi3InstantiateCoSimulation: %s, period %g s",
          PCVCC_FMU_MODEL_IDENTIFIER, PCVCC_PERIOD);
  return in;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
  UNUSED(instanceName);
  UNUSED(instantiationToken);
  UNUSED(resourcePath);
  UNUSED(visible);
  if (logMessage && loggingOn) logMessage(instanceEnvironment, fmi3Error, pcvcc_fmu_categories[PCVCC_FMU_CAT_ERROR],
                             "fmi3InstantiateModelExchange: " CS_ONLY);
  return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
  UNUSED(instanceName);
  UNUSED(instantiationToken);
  UNUSED(resourcePath);
  UNUSED(visible);
  UNUSED(clockUpdate);
  UNUSED(lockPreemption);
  UNUSED(unlockPreemption);
  if (logMessage && loggingOn) logMessage(instanceEnvironment, fmi3Error, pcvcc_fmu_categories[PCVCC_FMU_CAT_ERROR],
                             "fmi3InstantiateScheduledExecution: " CS_ONLY);
  return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
  Instance *in = CHECKED(instance, fmi3FreeInstance);
  if (!in) return;
  in->magic = 0; /* a second free, or a call after it, finds no instance */
  free(in);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
  Instance *in = CHECKED(instance, fmi3SetDebugLogging);
  if (!in) return fmi3Error;
  return (fmi3Status)fmu_set_debug_logging(&in->core, "fmi3SetDebugLogging", loggingOn ? 1 : 0, nCategories,
                                           categories);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
  Instance *in = CHECKED(instance, fmi3EnterInitializationMode);
  UNUSED(toleranceDefined); /* the step is explicit: no tolerance to honour */
  UNUSED(tolerance);
  UNUSED(stopTimeDefined); /* the controller runs until the importer stops stepping it */
  UNUSED(stopTime);
  if (!in) return fmi3Error;
  if (fmu_setup(&in->core, "fmi3EnterInitializationMode", startTime) != FMU_OK) return fmi3Error;
  in->core.st.phase = FMU_INITIALIZATION;
  return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
  Instance *in = CHECKED(instance, fmi3ExitInitializationMode);
  if (!in) return fmi3Error;
  /* eventModeUsed is false: straight into Step Mode */
  return (fmi3Status)fmu_exit_initialization(&in->core, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
  Instance *in = CHECKED(instance, fmi3Terminate);
  if (!in) return fmi3Error;
  in->core.st.phase = FMU_TERMINATED;
  return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
  Instance *in = CHECKED(instance, fmi3Reset);
  if (!in) return fmi3Error;
  fmu_reset(&in->core);
  return fmi3OK;
}

/* ------------------------------------------------------------------------------------------
 * Variables: Float64, Int32 (Integers) and Int64 (Enumerations) */

static void store_int32(void *values, size_t i, long long v) { ((fmi3Int32 *)values)[i] = (fmi3Int32)v; }
static long long load_int32(const void *values, size_t i) { return ((const fmi3Int32 *)values)[i]; }
static void store_int64(void *values, size_t i, long long v) { ((fmi3Int64 *)values)[i] = (fmi3Int64)v; }
static long long load_int64(const void *values, size_t i) { return (long long)((const fmi3Int64 *)values)[i]; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
  Instance *in = CHECKED(instance, fmi3GetFloat64);
  if (!in) return fmi3Error;
  return (fmi3Status)fmu_get_reals(&in->core, "fmi3GetFloat64", valueReferences, nValueReferences, values, nValues);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
  Instance *in = CHECKED(instance, fmi3SetFloat64);
  if (!in) return fmi3Error;
  return (fmi3Status)fmu_set_reals(&in->core, "fmi3SetFloat64", valueReferences, nValueReferences, values, nValues);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues) {
  Instance *in = CHECKED(instance, fmi3GetInt32);
  if (!in) return fmi3Error;
  return (fmi3Status)fmu_get_integers(&in->core, "fmi3GetInt32", 1u << FMU_T_INTEGER, valueReferences,
                                      nValueReferences, values, nValues, store_int32);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues) {
  Instance *in = CHECKED(instance, fmi3SetInt32);
  if (!in) return fmi3Error;
  return (fmi3Status)fmu_set_integers(&in->core, "fmi3SetInt32", 1u << FMU_T_INTEGER, valueReferences,
                                      nValueReferences, values, nValues, load_int32);
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int64 values[], size_t nValues) {
  Instance *in = CHECKED(instance, fmi3GetInt64);
  if (!in) return fmi3Error;
  return (fmi3Status)fmu_get_integers(&in->core, "fmi3GetInt64", 1u << FMU_T_ENUMERATION, valueReferences,
                                      nValueReferences, values, nValues, store_int64);
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int64 values[], size_t nValues) {
  Instance *in = CHECKED(instance, fmi3SetInt64);
  if (!in) return fmi3Error;
  return (fmi3Status)fmu_set_integers(&in->core, "fmi3SetInt64", 1u << FMU_T_ENUMERATION, valueReferences,
                                      nValueReferences, values, nValues, load_int64);
}

/* The types the FMU has no variables of: refused unless the call names none. */
static fmi3Status none(fmi3Instance instance, const char *fn, const char *type, unsigned phases,
                       const fmi3ValueReference vr[], size_t nvr, const void *values, size_t n_values) {
  Instance *in = (Instance *)instance;
  if (!in || in->magic != INSTANCE_MAGIC) return fmi3Error;
  return (fmi3Status)fmu_no_variables(&in->core, fn, type, phases, vr, nvr, values, n_values);
}

#define NO_GETTER(T, CT)                                                                                          \
  fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                        CT values[], size_t nValues) {                                                            \
    return none(instance, "fmi3Get" #T, #T, FMU_READABLE, valueReferences, nValueReferences, values, nValues);     \
  }
#define NO_SETTER(T, CT)                                                                                          \
  fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                        const CT values[], size_t nValues) {                                                      \
    return none(instance, "fmi3Set" #T, #T, FMU_SETTABLE, valueReferences, nValueReferences, (const void *)values,  \
                nValues);                                                                                         \
  }
NO_GETTER(Float32, fmi3Float32)
NO_GETTER(Int8, fmi3Int8)
NO_GETTER(UInt8, fmi3UInt8)
NO_GETTER(Int16, fmi3Int16)
NO_GETTER(UInt16, fmi3UInt16)
NO_GETTER(UInt32, fmi3UInt32)
NO_GETTER(UInt64, fmi3UInt64)
NO_GETTER(Boolean, fmi3Boolean)
NO_GETTER(String, fmi3String)
NO_SETTER(Float32, fmi3Float32)
NO_SETTER(Int8, fmi3Int8)
NO_SETTER(UInt8, fmi3UInt8)
NO_SETTER(Int16, fmi3Int16)
NO_SETTER(UInt16, fmi3UInt16)
NO_SETTER(UInt32, fmi3UInt32)
NO_SETTER(UInt64, fmi3UInt64)
NO_SETTER(Boolean, fmi3Boolean)
NO_SETTER(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
  UNUSED(valueSizes);
  return none(instance, "fmi3GetBinary", "Binary", FMU_READABLE, valueReferences, nValueReferences, values, nValues);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
  UNUSED(valueSizes);
  return none(instance, "fmi3SetBinary", "Binary", FMU_SETTABLE, valueReferences, nValueReferences,
              (const void *)values, nValues);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
  return none(instance, "fmi3GetClock", "Clock", FMU_READABLE, valueReferences, nValueReferences, values,
              nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
  return none(instance, "fmi3SetClock", "Clock", FMU_SETTABLE, valueReferences, nValueReferences,
              (const void *)values, nValueReferences);
}

/* ------------------------------------------------------------------------------------------
 * FMU state: get, set, free, serialize */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
  Instance *in = CHECKED(instance, fmi3GetFMUState);
  return in ? (fmi3Status)fmu_get_state(&in->core, "fmi3GetFMUState", "FMUState", FMUState) : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
  Instance *in = CHECKED(instance, fmi3SetFMUState);
  return in ? (fmi3Status)fmu_set_state(&in->core, "fmi3SetFMUState", "FMUState", FMUState) : fmi3Error;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
  Instance *in = CHECKED(instance, fmi3FreeFMUState);
  return in ? (fmi3Status)fmu_free_state(&in->core, "fmi3FreeFMUState", "FMUState", FMUState) : fmi3Error;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
  Instance *in = CHECKED(instance, fmi3SerializedFMUStateSize);
  return in ? (fmi3Status)fmu_state_size(&in->core, "fmi3SerializedFMUStateSize", "FMUState", FMUState, size)
            : fmi3Error;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
  Instance *in = CHECKED(instance, fmi3SerializeFMUState);
  return in ? (fmi3Status)fmu_serialize_state(&in->core, "fmi3SerializeFMUState", "FMUState", FMUState,
                                              (unsigned char *)serializedState, size)
            : fmi3Error;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
  Instance *in = CHECKED(instance, fmi3DeserializeFMUState);
  return in ? (fmi3Status)fmu_deserialize_state(&in->core, "fmi3DeserializeFMUState", "FMUState",
                                                (const unsigned char *)serializedState, size, FMUState)
            : fmi3Error;
}

/* ------------------------------------------------------------------------------------------
 * Stepping */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
  Instance *in = CHECKED(instance, fmi3DoStep);
  fmu_step_result result;
  fmu_status status;
  UNUSED(noSetFMUStatePriorToCurrentPoint); /* states are full copies: nothing to release */
  if (!in) return fmi3Error;
  if (fmu_null_pointer(&in->core, "fmi3DoStep", "eventHandlingNeeded", eventHandlingNeeded) ||
      fmu_null_pointer(&in->core, "fmi3DoStep", "terminateSimulation", terminateSimulation) ||
      fmu_null_pointer(&in->core, "fmi3DoStep", "earlyReturn", earlyReturn) ||
      fmu_null_pointer(&in->core, "fmi3DoStep", "lastSuccessfulTime", lastSuccessfulTime))
    return fmi3Error;
  status = fmu_do_step(&in->core, "fmi3DoStep", currentCommunicationPoint, communicationStepSize, FMU_OK,
                       in->early_return_allowed, &result);
  *eventHandlingNeeded = fmi3False;
  *terminateSimulation = result.terminate ? fmi3True : fmi3False;
  *earlyReturn = result.terminate && result.reached < currentCommunicationPoint + communicationStepSize;
  *lastSuccessfulTime = result.reached; /* the FMU's time on return, for any earlyReturn */
  return (fmi3Status)status;
}

/* ------------------------------------------------------------------------------------------
 * Not offered: stubs (FMI 3.0 2.5 asks for every function) */

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterEventMode", NO_EVENT_MODE); }

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3EnterStepMode", NO_EVENT_MODE ": initialization ends in Step Mode");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
  return unsupported(instance, "fmi3EvaluateDiscreteStates", "providesEvaluateDiscreteStates is false");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
  UNUSED(discreteStatesNeedUpdate);
  UNUSED(terminateSimulation);
  UNUSED(nominalsOfContinuousStatesChanged);
  UNUSED(valuesOfContinuousStatesChanged);
  UNUSED(nextEventTimeDefined);
  UNUSED(nextEventTime);
  return unsupported(instance, "fmi3UpdateDiscreteStates", NO_EVENT_MODE);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
  UNUSED(valueReference);
  UNUSED(nDependencies);
  return unsupported(instance, "fmi3GetNumberOfVariableDependencies", "providesPerElementDependencies is false");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
  UNUSED(dependent);
  UNUSED(elementIndicesOfDependent);
  UNUSED(independents);
  UNUSED(elementIndicesOfIndependents);
  UNUSED(dependencyKinds);
  UNUSED(nDependencies);
  return unsupported(instance, "fmi3GetVariableDependencies", "providesPerElementDependencies is false");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
  UNUSED(unknowns);
  UNUSED(nUnknowns);
  UNUSED(knowns);
  UNUSED(nKnowns);
  UNUSED(seed);
  UNUSED(nSeed);
  UNUSED(sensitivity);
  UNUSED(nSensitivity);
  return unsupported(instance, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
  UNUSED(unknowns);
  UNUSED(nUnknowns);
  UNUSED(knowns);
  UNUSED(nKnowns);
  UNUSED(seed);
  UNUSED(nSeed);
  UNUSED(sensitivity);
  UNUSED(nSensitivity);
  return unsupported(instance, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3EnterConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3ExitConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(intervals);
  UNUSED(qualifiers);
  return unsupported(instance, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(counters);
  UNUSED(resolutions);
  UNUSED(qualifiers);
  return unsupported(instance, "fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(shifts);
  return unsupported(instance, "fmi3GetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(counters);
  UNUSED(resolutions);
  return unsupported(instance, "fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(intervals);
  return unsupported(instance, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(counters);
  UNUSED(resolutions);
  return unsupported(instance, "fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(shifts);
  return unsupported(instance, "fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(counters);
  UNUSED(resolutions);
  return unsupported(instance, "fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
  UNUSED(valueReferences);
  UNUSED(nValueReferences);
  UNUSED(orders);
  UNUSED(values);
  UNUSED(nValues);
  return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
  UNUSED(clockReference);
  UNUSED(activationTime);
  return unsupported(instance, "fmi3ActivateModelPartition", CS_ONLY);
}

/* Model Exchange only */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3EnterContinuousTimeMode", CS_ONLY);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
  UNUSED(noSetFMUStatePriorToCurrentPoint);
  UNUSED(enterEventMode);
  UNUSED(terminateSimulation);
  return unsupported(instance, "fmi3CompletedIntegratorStep", CS_ONLY);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
  UNUSED(time);
  return unsupported(instance, "fmi3SetTime", CS_ONLY ": only fmi3DoStep advances time");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
  UNUSED(continuousStates);
  UNUSED(nContinuousStates);
  return unsupported(instance, "fmi3SetContinuousStates", CS_ONLY);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
  UNUSED(derivatives);
  UNUSED(nContinuousStates);
  return unsupported(instance, "fmi3GetContinuousStateDerivatives", CS_ONLY);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
  UNUSED(eventIndicators);
  UNUSED(nEventIndicators);
  return unsupported(instance, "fmi3GetEventIndicators", CS_ONLY);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
  UNUSED(continuousStates);
  UNUSED(nContinuousStates);
  return unsupported(instance, "fmi3GetContinuousStates", CS_ONLY);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
  UNUSED(nominals);
  UNUSED(nContinuousStates);
  return unsupported(instance, "fmi3GetNominalsOfContinuousStates", CS_ONLY);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
  UNUSED(nEventIndicators);
  return unsupported(instance, "fmi3GetNumberOfEventIndicators", CS_ONLY);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
  UNUSED(nContinuousStates);
  return unsupported(instance, "fmi3GetNumberOfContinuousStates", CS_ONLY);
}
