/* fmu_api.h: the core API the FMI wrappers call, the same for every model (fmu_types.h). Included by a
 * model's header after it has defined fmu_core (with the fields emit, alloc, release, env, name,
 * categories, st) and fmu_state (with phase, dyn.time and dyn.ended), FMU_SERIAL_TAG and, through its
 * rendered config header, PCVCC_FMU_GUID, PCVCC_FMU_FMI_VERSION and the log categories. */
#ifndef PCVCC_FMU_API_H
#define PCVCC_FMU_API_H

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

#endif /* PCVCC_FMU_API_H */
