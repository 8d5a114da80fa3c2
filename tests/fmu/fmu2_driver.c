/* A C importer of the FMU's binary for valgrind (test_fmu_memory.py): instantiate, step with
 * the built-in path, roll back with get / set / serialized states, a NaN input and its
 * discard, wrong calls, terminate and free. Linked with the FMU's sources/ (fmu2.c and the
 * generated C) and compiled against pcvcc_fmu_config.h for the value references. Exit status 0
 * when every call returned what it should; the logger prints to stdout. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "pcvcc_fmu_config.h"

static int failures = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
  (void)env;
  printf("[%s] %d %s: %s\n", name ? name : "?", (int)status, category ? category : "", message ? message : "");
}

static void expect(const char *what, int got, int want) {
  if (got != want) {
    printf("FAIL %s: status %d, expected %d\n", what, got, want);
    failures++;
  }
}

int main(void) {
  const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  const fmi2CallbackFunctions no_memory = {logger, NULL, NULL, NULL, NULL};
  fmi2ValueReference vr_q[PCVCC_FMU_N_Q], vr_omega[PCVCC_FMU_N_OMEGA], vr_seq = PCVCC_FMU_VR_SEQ,
      vr_fault = PCVCC_FMU_VR_FAULT;
  fmi2Real q[PCVCC_FMU_N_Q], omega[PCVCC_FMU_N_OMEGA], again[PCVCC_FMU_N_OMEGA], nan_value = NAN;
  fmi2Integer seq, fault;
  fmi2FMUstate state = NULL, restored = NULL;
  fmi2Byte *bytes;
  size_t size = 0;
  fmi2Component c;
  int i, n;

  expect("wrong GUID", fmi2Instantiate("x", fmi2CoSimulation, "{nope}", "", &cb, 0, 0) == NULL, 1);
  expect("no memory callbacks", fmi2Instantiate("x", fmi2CoSimulation, PCVCC_FMU_GUID, "", &no_memory, 0, 0) == NULL,
         1);
  c = fmi2Instantiate("driver", fmi2CoSimulation, PCVCC_FMU_GUID, "", &cb, 0, 1);
  if (!c) return 1;
  for (i = 0; i < PCVCC_FMU_N_Q; ++i) vr_q[i] = PCVCC_FMU_VR_Q + i;
  for (i = 0; i < PCVCC_FMU_N_OMEGA; ++i) vr_omega[i] = PCVCC_FMU_VR_OMEGA + i;
  expect("doStep before init", fmi2DoStep(c, 0.0, PCVCC_PERIOD, 1), fmi2Error);
  expect("setup", fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
  expect("enter", fmi2EnterInitializationMode(c), fmi2OK);
  expect("exit", fmi2ExitInitializationMode(c), fmi2OK);
  expect("get q", fmi2GetReal(c, vr_q, PCVCC_FMU_N_Q, q), fmi2OK);
  for (n = 0; n < 200; ++n) { /* 200 periods, q drifting a little, seq fresh */
    q[0] += 1e-5;
    seq = n + 2;
    expect("set q", fmi2SetReal(c, vr_q, PCVCC_FMU_N_Q, q), fmi2OK);
    expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
    expect("step", fmi2DoStep(c, n * PCVCC_PERIOD, PCVCC_PERIOD, 1), fmi2OK);
  }
  expect("bad step size", fmi2DoStep(c, 200 * PCVCC_PERIOD, 1.5 * PCVCC_PERIOD, 1), fmi2Error);
  expect("NULL value[]", fmi2GetReal(c, vr_omega, PCVCC_FMU_N_OMEGA, NULL), fmi2Error);
  expect("get state", fmi2GetFMUstate(c, &state), fmi2OK);
  expect("get state again (reused)", fmi2GetFMUstate(c, &state), fmi2OK);
  expect("size", fmi2SerializedFMUstateSize(c, state, &size), fmi2OK);
  bytes = (fmi2Byte *)malloc(size);
  expect("serialize", fmi2SerializeFMUstate(c, state, bytes, size), fmi2OK);
  seq = 500; /* a fresh measurement for the next step (the state keeps the previous seq) */
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("10-period step", fmi2DoStep(c, 200 * PCVCC_PERIOD, 10 * PCVCC_PERIOD, 1), fmi2OK);
  expect("omega", fmi2GetReal(c, vr_omega, PCVCC_FMU_N_OMEGA, omega), fmi2OK);
  expect("deserialize", fmi2DeSerializeFMUstate(c, bytes, size, &restored), fmi2OK);
  expect("set restored", fmi2SetFMUstate(c, restored), fmi2OK);
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("10-period step again", fmi2DoStep(c, 200 * PCVCC_PERIOD, 10 * PCVCC_PERIOD, 1), fmi2OK);
  expect("omega again", fmi2GetReal(c, vr_omega, PCVCC_FMU_N_OMEGA, again), fmi2OK);
  expect("same omega", memcmp(omega, again, sizeof omega) == 0, 1);
  expect("set nan", fmi2SetReal(c, vr_q, 1, &nan_value), fmi2Warning);
  seq = 1000;
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("nan step", fmi2DoStep(c, 210 * PCVCC_PERIOD, PCVCC_PERIOD, 1), fmi2Discard);
  expect("fault", fmi2GetInteger(c, &vr_fault, 1, &fault), fmi2OK);
  expect("fault is input", fault & PCVCC_FAULT_INPUT, PCVCC_FAULT_INPUT);
  expect("step after discard", fmi2DoStep(c, 211 * PCVCC_PERIOD, PCVCC_PERIOD, 1), fmi2Error);
  expect("roll back", fmi2SetFMUstate(c, state), fmi2OK);
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("step after rollback", fmi2DoStep(c, 200 * PCVCC_PERIOD, PCVCC_PERIOD, 1), fmi2OK);
  expect("free state", fmi2FreeFMUstate(c, &state), fmi2OK);
  expect("free restored", fmi2FreeFMUstate(c, &restored), fmi2OK);
  expect("free NULL state", fmi2FreeFMUstate(c, &state), fmi2OK);
  expect("terminate", fmi2Terminate(c), fmi2OK);
  expect("reset", fmi2Reset(c), fmi2OK);
  expect("NULL instance", fmi2DoStep(NULL, 0.0, PCVCC_PERIOD, 1), fmi2Error);
  free(bytes);
  fmi2FreeInstance(c);
  fmi2FreeInstance(NULL);
  printf("%s: %d failures\n", PCVCC_FMU_MODEL_IDENTIFIER, failures);
  return failures ? 1 : 0;
}
