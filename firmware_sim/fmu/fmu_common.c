/* fmu_common.c: the part of the FMU core that is the same for every model (fmu_api.h): logging, the
 * state and NULL checks, log categories, FMU states and their serialization. Compiled into each FMU
 * against that FMU's fmu_core.h (the controller's or the plant's): the model defines fmu_core and
 * fmu_state and validates a restored state (fmu_state_problem). Hand-written. */
#include "fmu_core.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

/* ------------------------------------------------------------------------------------------
 * Logging and checks */

void fmu_log(fmu_core *c, fmu_status status, int category, const char *fmt, ...) {
  char text[FMU_MESSAGE_SIZE];
  va_list ap;
  if (!c->emit || !(c->categories & (1u << category))) return; /* only enabled categories log */
  va_start(ap, fmt);
  vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  c->emit(c->env, c->name, status, pcvcc_fmu_categories[category], text);
}

const char *fmu_phase_name(fmu_phase p) {
  switch (p) {
    case FMU_INSTANTIATED: return "instantiated";
    case FMU_INITIALIZATION: return "initialization mode";
    case FMU_STEP_MODE: return "step mode";
    case FMU_STEP_FAILED: return "step failed (the run ended)";
    case FMU_TERMINATED: return "terminated";
    default: return "error";
  }
}

int fmu_allowed(fmu_core *c, const char *fn, unsigned phases) {
  if (!((unsigned)c->st.phase & phases)) {
    const char *hint = c->st.phase == FMU_STEP_FAILED || c->st.dyn.ended
                           ? ": the FMU ended the run at a stopping fault (on_fault = end); call Terminate or "
                             "Reset, or roll back with SetFMUstate"
                           : "";
    FMU_ERROR_LOG(c, "%s: not allowed in state %s%s", fn, fmu_phase_name(c->st.phase), hint);
    return 0;
  }
  fmu_log(c, FMU_OK, PCVCC_FMU_CAT_CALLS, "%s (state %s)", fn, fmu_phase_name(c->st.phase));
  return 1;
}

int fmu_null(fmu_core *c, const char *fn, const char *what, const void *ptr, size_t n) {
  if (n > 0 && ptr == NULL) {
    FMU_ERROR_LOG(c, "%s: %s is NULL with n = %lu", fn, what, (unsigned long)n);
    return 1;
  }
  return 0;
}

int fmu_null_pointer(fmu_core *c, const char *fn, const char *what, const void *ptr) {
  if (ptr == NULL) {
    FMU_ERROR_LOG(c, "%s: %s is NULL", fn, what);
    return 1;
  }
  return 0;
}

fmu_status fmu_set_debug_logging(fmu_core *c, const char *fn, int on, size_t n, const char *const categories[]) {
  unsigned chosen = 0;
  size_t i;
  int j;
  if (fmu_null(c, fn, "categories[]", categories, n)) return FMU_ERROR;
  for (i = 0; i < n; ++i) {
    int found = -1;
    for (j = 0; categories[i] && j < PCVCC_FMU_N_CATEGORIES; ++j)
      if (strcmp(categories[i], pcvcc_fmu_categories[j]) == 0) found = j;
    if (found < 0) {
      char names[256] = "";
      for (j = 0; j < PCVCC_FMU_N_CATEGORIES; ++j) {
        if (j) strncat(names, ", ", sizeof names - strlen(names) - 1);
        strncat(names, pcvcc_fmu_categories[j], sizeof names - strlen(names) - 1);
      }
      FMU_ERROR_LOG(c, "%s: unknown log category %s (allowed: %s)", fn, categories[i] ? categories[i] : "(NULL)",
                    names);
      return FMU_ERROR;
    }
    chosen |= 1u << found;
  }
  /* no categories: all of them on or off; with categories and loggingOn, only those (FMI 2.0
     2.1.5) or those as well (FMI 3.0 2.3.1); without loggingOn, those off */
  if (n == 0) c->categories = on ? (1u << PCVCC_FMU_N_CATEGORIES) - 1u : 0u;
  else if (on) c->categories = PCVCC_FMU_FMI_VERSION == 2 ? chosen : c->categories | chosen;
  else c->categories &= ~chosen;
  return FMU_OK;
}

fmu_status fmu_no_variables(fmu_core *c, const char *fn, const char *type, unsigned phases, const void *vr,
                            size_t nvr, const void *values, size_t n_values) {
  if (!fmu_allowed(c, fn, phases)) return FMU_ERROR;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (nvr > 0) {
    FMU_ERROR_LOG(c, "%s: the FMU has no %s variables (value reference %u)", fn, type, ((const unsigned int *)vr)[0]);
    return FMU_ERROR;
  }
  return FMU_OK;
}

/* ------------------------------------------------------------------------------------------
 * FMU states */

#define SNAPSHOT_MAGIC 0x50435653u /* "PCVS": an FMU state this FMU handed out */

typedef struct {
  unsigned magic; /* SNAPSHOT_MAGIC while alive */
  fmu_state state;
} snapshot;

static snapshot *snapshot_of(void *state) {
  snapshot *snap = (snapshot *)state;
  return snap && snap->magic == SNAPSHOT_MAGIC ? snap : NULL;
}

/* A snapshot to fill: *slot's when it is one of ours, else a new one; NULL after logging. */
static snapshot *snapshot_for(fmu_core *c, const char *fn, const char *arg, void **slot) {
  snapshot *snap = *slot ? snapshot_of(*slot) : NULL;
  if (*slot && !snap) {
    FMU_ERROR_LOG(c, "%s: *%s is neither NULL nor a state of this FMU", fn, arg);
    return NULL;
  }
  if (!snap) {
    snap = (snapshot *)c->alloc(c->env, sizeof(snapshot));
    if (!snap) FMU_ERROR_LOG(c, "%s: out of memory", fn);
  }
  return snap;
}

static snapshot *live_snapshot(fmu_core *c, const char *fn, const char *arg, void *state) {
  snapshot *snap = snapshot_of(state);
  if (!snap) FMU_ERROR_LOG(c, "%s: %s is not a state of this FMU (NULL, freed, or from elsewhere)", fn, arg);
  return snap;
}

fmu_status fmu_get_state(fmu_core *c, const char *fn, const char *arg, void **slot) {
  snapshot *snap;
  if (fmu_null_pointer(c, fn, arg, slot)) return FMU_ERROR;
  snap = snapshot_for(c, fn, arg, slot);
  if (!snap) return FMU_ERROR;
  snap->magic = SNAPSHOT_MAGIC;
  snap->state = c->st;
  *slot = snap;
  return FMU_OK;
}

fmu_status fmu_set_state(fmu_core *c, const char *fn, const char *arg, void *state) {
  snapshot *snap = live_snapshot(c, fn, arg, state);
  if (!snap) return FMU_ERROR;
  c->st = snap->state;
  return FMU_OK;
}

fmu_status fmu_free_state(fmu_core *c, const char *fn, const char *arg, void **slot) {
  snapshot *snap;
  if (fmu_null_pointer(c, fn, arg, slot)) return FMU_ERROR;
  if (!*slot) return FMU_OK;
  snap = live_snapshot(c, fn, arg, *slot);
  if (!snap) return FMU_ERROR;
  snap->magic = 0;
  c->release(c->env, snap);
  *slot = NULL;
  return FMU_OK;
}

fmu_status fmu_state_size(fmu_core *c, const char *fn, const char *arg, void *state, size_t *size) {
  if (fmu_null_pointer(c, fn, "size", size) || !live_snapshot(c, fn, arg, state)) return FMU_ERROR;
  *size = sizeof(fmu_serialized);
  return FMU_OK;
}

/* FNV-1a, 64 bit: a checksum that any change of one byte changes. */
static unsigned long long fnv1a(const unsigned char *bytes, size_t n) {
  unsigned long long h = 1469598103934665603ULL;
  size_t i;
  for (i = 0; i < n; ++i) {
    h ^= bytes[i];
    h *= 1099511628211ULL;
  }
  return h;
}

fmu_status fmu_serialize_state(fmu_core *c, const char *fn, const char *arg, void *state, unsigned char *bytes,
                               size_t size) {
  snapshot *snap = live_snapshot(c, fn, arg, state);
  fmu_serialized ser;
  if (!snap || fmu_null(c, fn, "serializedState[]", bytes, size)) return FMU_ERROR;
  if (size != sizeof ser) {
    FMU_ERROR_LOG(c, "%s: size is %lu, the state needs %lu bytes", fn, (unsigned long)size, (unsigned long)sizeof ser);
    return FMU_ERROR;
  }
  memset(&ser, 0, sizeof ser);
  strncpy(ser.tag, FMU_SERIAL_TAG, sizeof ser.tag - 1);
  strncpy(ser.guid, PCVCC_FMU_GUID, sizeof ser.guid - 1);
  ser.state = snap->state;
  ser.checksum = fnv1a((const unsigned char *)&ser, offsetof(fmu_serialized, checksum));
  memcpy(bytes, &ser, sizeof ser);
  return FMU_OK;
}

fmu_status fmu_deserialize_state(fmu_core *c, const char *fn, const char *arg, const unsigned char *bytes,
                                 size_t size, void **slot) {
  fmu_serialized ser;
  snapshot *snap;
  char why[200];
  const char *problem;
  if (fmu_null_pointer(c, fn, arg, slot) || fmu_null(c, fn, "serializedState[]", bytes, size)) return FMU_ERROR;
  if (size != sizeof ser) {
    FMU_ERROR_LOG(c, "%s: size is %lu, a state of this FMU has %lu bytes", fn, (unsigned long)size,
                  (unsigned long)sizeof ser);
    return FMU_ERROR;
  }
  memcpy(&ser, bytes, sizeof ser);
  if (memchr(ser.tag, '\0', sizeof ser.tag) == NULL || memchr(ser.guid, '\0', sizeof ser.guid) == NULL ||
      strcmp(ser.tag, FMU_SERIAL_TAG) != 0 || strcmp(ser.guid, PCVCC_FMU_GUID) != 0) {
    FMU_ERROR_LOG(c, "%s: the bytes are not a serialized state of this FMU (GUID %s)", fn, PCVCC_FMU_GUID);
    return FMU_ERROR;
  }
  if (ser.checksum != fnv1a(bytes, offsetof(fmu_serialized, checksum))) {
    FMU_ERROR_LOG(c, "%s: the serialized state's checksum does not match its bytes (corrupted)", fn);
    return FMU_ERROR;
  }
  problem = fmu_state_problem(c, &ser.state, why, sizeof why);
  if (problem) {
    FMU_ERROR_LOG(c, "%s: the serialized state is refused: %s", fn, problem);
    return FMU_ERROR;
  }
  snap = snapshot_for(c, fn, arg, slot);
  if (!snap) return FMU_ERROR;
  snap->magic = SNAPSHOT_MAGIC;
  snap->state = ser.state;
  *slot = snap;
  return FMU_OK;
}
