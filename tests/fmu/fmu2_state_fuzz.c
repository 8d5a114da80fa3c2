/* A C importer of the FMI 2.0 FMU's binary that restores one serialized FMU state and steps it
 * (test_fmu_state_restore.py runs it once per case, each in its own process under a timeout).
 *
 *   state_fuzz CASE SEED
 *
 * CASE: "random" flips SEED-chosen bytes of a state serialized after a few steps; "resealed" does
 * the same and writes the checksum anew (so that only the state's own validation stands between
 * the bytes and the step); "task7" and "knext" set the task to 7 or the next sample instant to
 * -1e12, resealed. The state is deserialized; when the FMU takes it, it is set and stepped for
 * 20 periods. Prints "refused" or "accepted N" (N doSteps returned), exit status 0; anything else
 * (a crash, a hang) is the test's failure. Linked with the FMU's sources/. */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "pcvcc_fmu.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
  (void)env;
  (void)name;
  (void)status;
  (void)category;
  (void)message;
}

/* The FMU's checksum of a serialized state (FNV-1a, 64 bit, of every byte before it). */
static void reseal(fmi2Byte *bytes) {
  unsigned long long h = 1469598103934665603ULL;
  size_t i;
  fmu_serialized ser;
  for (i = 0; i < offsetof(fmu_serialized, checksum); ++i) {
    h ^= (unsigned char)bytes[i];
    h *= 1099511628211ULL;
  }
  memcpy(&ser, bytes, sizeof ser);
  ser.checksum = h;
  memcpy(bytes, &ser, sizeof ser);
}

static unsigned long long next_random(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return *s >> 33;
}

int main(int argc, char **argv) {
  const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  fmi2ValueReference vr_task = PCVCC_FMU_VR_TASK;
  fmi2Integer task = 1;
  fmi2FMUstate state = NULL;
  fmi2Byte *bytes;
  size_t size = 0, i;
  fmi2Component c;
  fmu_serialized ser;
  unsigned long long seed;
  int k, steps = 0;
  const char *mode;
  if (argc != 3) return 2;
  mode = argv[1];
  seed = strtoull(argv[2], NULL, 10) + 1;
  c = fmi2Instantiate("fuzz", fmi2CoSimulation, PCVCC_FMU_GUID, "", &cb, 0, 0);
  if (!c || fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) != fmi2OK || fmi2EnterInitializationMode(c) != fmi2OK ||
      fmi2SetInteger(c, &vr_task, 1, &task) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK)
    return 3;
  for (k = 0; k < 5; ++k)
    if (fmi2DoStep(c, k * PCVCC_PERIOD, PCVCC_PERIOD, fmi2True) != fmi2OK) return 3;
  if (fmi2GetFMUstate(c, &state) != fmi2OK || fmi2SerializedFMUstateSize(c, state, &size) != fmi2OK) return 3;
  bytes = (fmi2Byte *)malloc(size);
  if (!bytes || fmi2SerializeFMUstate(c, state, bytes, size) != fmi2OK) return 3;
  fmi2FreeFMUstate(c, &state);
  if (strcmp(mode, "random") == 0 || strcmp(mode, "resealed") == 0) {
    const int flips = 1 + (int)(next_random(&seed) % 8);
    for (k = 0; k < flips; ++k) {
      /* within the state's bytes (past the tag and GUID, before the checksum): what a corrupt
         file or a hostile caller changes */
      const size_t at = offsetof(fmu_serialized, state) + next_random(&seed) % sizeof(fmu_state);
      bytes[at] = (fmi2Byte)(bytes[at] ^ (fmi2Byte)(1 + next_random(&seed) % 255));
    }
    if (strcmp(mode, "resealed") == 0) reseal(bytes);
  } else if (strcmp(mode, "task7") == 0 || strcmp(mode, "knext") == 0) {
    memcpy(&ser, bytes, sizeof ser);
    if (strcmp(mode, "task7") == 0) ser.state.set.task = 7;
    else ser.state.dyn.k_next = -1e12;
    memcpy(bytes, &ser, sizeof ser);
    reseal(bytes);
  } else {
    return 2;
  }
  if (fmi2DeSerializeFMUstate(c, bytes, size, &state) != fmi2OK) {
    printf("refused\n");
    free(bytes);
    fmi2FreeInstance(c);
    return 0;
  }
  if (fmi2SetFMUstate(c, state) == fmi2OK) {
    fmi2Real t = 0.0;
    fmi2ValueReference vr_time;
    (void)vr_time;
    for (i = 0; i < 20; ++i) {
      /* the FMU's own time: whatever the state said */
      fmi2Status st;
      memcpy(&ser, bytes, sizeof ser);
      t = ser.state.dyn.time + (fmi2Real)i * PCVCC_PERIOD;
      st = fmi2DoStep(c, t, PCVCC_PERIOD, fmi2True);
      steps++;
      if (st == fmi2Error || st == fmi2Fatal) break;
    }
  }
  printf("accepted %d\n", steps);
  fmi2FreeFMUstate(c, &state);
  free(bytes);
  fmi2FreeInstance(c);
  return 0;
}
