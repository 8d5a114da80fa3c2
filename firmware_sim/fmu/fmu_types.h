/* fmu_types.h: what every FMU of pcvcc shares, whatever its model: call statuses, the FMI states an
 * entry point may be called in, the kinds of variables, the wrapper's callbacks. The FMI 2.0 and 3.0
 * wrappers (fmu2.c, fmu3.c) and the shared core (fmu_common.c) are written against these and the
 * API of fmu_api.h; each model (the controller, pcvcc_fmu.h; the plant, plant_fmu/plant_fmu.h)
 * defines its fmu_core and fmu_state and ships a fmu_core.h that includes its header. Hand-written. */
#ifndef PCVCC_FMU_TYPES_H
#define PCVCC_FMU_TYPES_H

#include <stddef.h>

/* Call statuses: the values of fmi2Status and fmi3Status. */
typedef enum { FMU_OK = 0, FMU_WARNING = 1, FMU_DISCARD = 2, FMU_ERROR = 3 } fmu_status;

/* What a row of the rendered variable table names (PCVCC_FMU_VARIABLES). */
typedef enum { FMU_T_REAL, FMU_T_INTEGER, FMU_T_ENUMERATION } fmu_type;
typedef enum { FMU_A_INDEPENDENT, FMU_A_INPUT, FMU_A_TUNABLE, FMU_A_FIXED, FMU_A_OUTPUT, FMU_A_LOCAL } fmu_access;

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

/* The wrapper's logger: the text is final (no format). */
typedef void (*fmu_emit_fn)(void *env, const char *instance, fmu_status status, const char *category,
                            const char *text);

/* The wrapper's heap for FMU states: zeroed memory, or NULL (FMI 2.0: the importer's
 * allocateMemory / freeMemory; FMI 3.0, which has no memory callbacks: calloc / free). */
typedef void *(*fmu_alloc_fn)(void *env, size_t bytes);
typedef void (*fmu_free_fn)(void *env, void *block);

/* What a doStep reached. */
typedef struct {
  int terminate;        /* 1: the FMU ended the run (on_fault = end) */
  double reached;       /* the FMU's time on return [s] */
} fmu_step_result;

#endif /* PCVCC_FMU_TYPES_H */
