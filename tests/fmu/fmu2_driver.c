/* A C importer of the FMI 2.0 FMU's binary for valgrind (test_fmu_memory.py): two live instances,
 * stepping at 1 ms, 1.5 ms and 10 ms with the built-in path, rolled back with get / set /
 * serialized states, a NaN input that stops the robot and the run goes on (on_fault = continue),
 * the same NaN ending the run of an on_fault = end instance (fmi2Discard, fmi2Terminated), wrong
 * calls, terminate, reset and free. Linked with the FMU's sources/ (fmu2.c, the core and the
 * generated C) and compiled against pcvcc_fmu_config.h for the value references. Exit status 0
 * when every call returned what it should; the logger prints to stdout. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "pcvcc_fmu.h"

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

static fmi2Component started(const fmi2CallbackFunctions *cb, const char *name, int on_fault) {
  fmi2ValueReference vr_task = PCVCC_FMU_VR_TASK, vr_on_fault = PCVCC_FMU_VR_ON_FAULT;
  fmi2Integer task = 1, value = on_fault;
  fmi2Component c = fmi2Instantiate(name, fmi2CoSimulation, PCVCC_FMU_GUID, "", cb, 0, 1);
  if (!c) return NULL;
  expect("doStep before init", fmi2DoStep(c, 0.0, PCVCC_PERIOD, 1), fmi2Error);
  expect("setup", fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
  expect("enter", fmi2EnterInitializationMode(c), fmi2OK);
  expect("task", fmi2SetInteger(c, &vr_task, 1, &task), fmi2OK);
  expect("on_fault", fmi2SetInteger(c, &vr_on_fault, 1, &value), fmi2OK);
  expect("exit", fmi2ExitInitializationMode(c), fmi2OK);
  return c;
}

int main(void) {
  const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  const fmi2CallbackFunctions no_memory = {logger, NULL, NULL, NULL, NULL};
  fmi2ValueReference vr_q[PCVCC_FMU_N_Q], vr_omega[PCVCC_FMU_N_OMEGA], vr_seq = PCVCC_FMU_VR_SEQ,
      vr_fault = PCVCC_FMU_VR_FAULT;
  fmi2Real q[PCVCC_FMU_N_Q], omega[PCVCC_FMU_N_OMEGA], again[PCVCC_FMU_N_OMEGA], nan_value = NAN, t = 0.0, last = -1;
  fmi2Integer seq, fault;
  fmi2Boolean terminated = fmi2False;
  fmi2FMUstate state = NULL, restored = NULL;
  fmi2Byte *bytes;
  size_t size = 0;
  fmi2Component c, ender;
  int i, n;

  expect("wrong GUID", fmi2Instantiate("x", fmi2CoSimulation, "{nope}", "", &cb, 0, 1) == NULL, 1);
  expect("no memory callbacks", fmi2Instantiate("x", fmi2CoSimulation, PCVCC_FMU_GUID, "", &no_memory, 0, 1) == NULL,
         1);
  c = started(&cb, "driver", 0);
  ender = started(&cb, "ender", PCVCC_FMU_ON_FAULT_END); /* a second live instance in the process */
  if (!c || !ender) return 1;
  for (i = 0; i < PCVCC_FMU_N_Q; ++i) vr_q[i] = PCVCC_FMU_VR_Q + i;
  for (i = 0; i < PCVCC_FMU_N_OMEGA; ++i) vr_omega[i] = PCVCC_FMU_VR_OMEGA + i;
  expect("get q", fmi2GetReal(c, vr_q, PCVCC_FMU_N_Q, q), fmi2OK);
  for (n = 0; n < 200; ++n) { /* 200 periods, q drifting a little, seq fresh: both instances */
    q[0] += 1e-5;
    seq = n + 1;
    expect("set q", fmi2SetReal(c, vr_q, PCVCC_FMU_N_Q, q), fmi2OK);
    expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
    expect("step", fmi2DoStep(c, t, PCVCC_PERIOD, 1), fmi2OK);
    expect("set q (ender)", fmi2SetReal(ender, vr_q, PCVCC_FMU_N_Q, q), fmi2OK);
    expect("set seq (ender)", fmi2SetInteger(ender, &vr_seq, 1, &seq), fmi2OK);
    expect("step (ender)", fmi2DoStep(ender, t, PCVCC_PERIOD, 1), fmi2OK);
    t += PCVCC_PERIOD;
  }
  expect("a 1.5-period step", fmi2DoStep(c, t, 1.5 * PCVCC_PERIOD, 1), fmi2OK);
  t += 1.5 * PCVCC_PERIOD;
  expect("a half-period step", fmi2DoStep(c, t, 0.5 * PCVCC_PERIOD, 1), fmi2OK);
  t += 0.5 * PCVCC_PERIOD;
  expect("a zero step", fmi2DoStep(c, t, 0.0, 1), fmi2Error);
  expect("NULL value[]", fmi2GetReal(c, vr_omega, PCVCC_FMU_N_OMEGA, NULL), fmi2Error);
  expect("get state", fmi2GetFMUstate(c, &state), fmi2OK);
  expect("get state again (reused)", fmi2GetFMUstate(c, &state), fmi2OK);
  expect("size", fmi2SerializedFMUstateSize(c, state, &size), fmi2OK);
  bytes = (fmi2Byte *)malloc(size);
  expect("serialize", fmi2SerializeFMUstate(c, state, bytes, size), fmi2OK);
  seq = 500; /* a fresh measurement for the next step (the state keeps the previous seq) */
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("10-period step", fmi2DoStep(c, t, 10 * PCVCC_PERIOD, 1), fmi2OK);
  expect("omega", fmi2GetReal(c, vr_omega, PCVCC_FMU_N_OMEGA, omega), fmi2OK);
  expect("deserialize", fmi2DeSerializeFMUstate(c, bytes, size, &restored), fmi2OK);
  expect("set restored", fmi2SetFMUstate(c, restored), fmi2OK);
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("10-period step again", fmi2DoStep(c, t, 10 * PCVCC_PERIOD, 1), fmi2OK);
  expect("omega again", fmi2GetReal(c, vr_omega, PCVCC_FMU_N_OMEGA, again), fmi2OK);
  expect("same omega", memcmp(omega, again, sizeof omega) == 0, 1);
  t += 10 * PCVCC_PERIOD;
  /* on_fault = continue: a NaN stops the robot with a warning, and the run goes on */
  expect("set nan", fmi2SetReal(c, vr_q, 1, &nan_value), fmi2Warning);
  seq = 1000;
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("nan step", fmi2DoStep(c, t, PCVCC_PERIOD, 1), fmi2Warning);
  expect("fault", fmi2GetInteger(c, &vr_fault, 1, &fault), fmi2OK);
  expect("fault is input", fault & PCVCC_FAULT_INPUT, PCVCC_FAULT_INPUT);
  expect("step after the stop", fmi2DoStep(c, t + PCVCC_PERIOD, PCVCC_PERIOD, 1), fmi2OK);
  /* on_fault = end: the same NaN ends the run at its instant */
  t = 200 * PCVCC_PERIOD;
  expect("set nan (ender)", fmi2SetReal(ender, vr_q, 1, &nan_value), fmi2Warning);
  expect("nan step (ender)", fmi2DoStep(ender, t, 3 * PCVCC_PERIOD, 1), fmi2Discard);
  expect("terminated", fmi2GetBooleanStatus(ender, fmi2Terminated, &terminated), fmi2OK);
  expect("terminated is true", terminated == fmi2True, 1);
  expect("last successful time", fmi2GetRealStatus(ender, fmi2LastSuccessfulTime, &last), fmi2OK);
  expect("at the fault's instant", fabs(last - t) < 1e-12, 1);
  expect("step after the end", fmi2DoStep(ender, last, PCVCC_PERIOD, 1), fmi2Error);
  expect("terminate (ender)", fmi2Terminate(ender), fmi2OK);
  expect("roll back", fmi2SetFMUstate(c, state), fmi2OK);
  expect("set seq", fmi2SetInteger(c, &vr_seq, 1, &seq), fmi2OK);
  expect("step after rollback", fmi2DoStep(c, 202 * PCVCC_PERIOD, PCVCC_PERIOD, 1), fmi2OK);
  expect("free state", fmi2FreeFMUstate(c, &state), fmi2OK);
  expect("free restored", fmi2FreeFMUstate(c, &restored), fmi2OK);
  expect("free NULL state", fmi2FreeFMUstate(c, &state), fmi2OK);
  expect("terminate", fmi2Terminate(c), fmi2OK);
  expect("reset", fmi2Reset(c), fmi2OK);
  expect("NULL instance", fmi2DoStep(NULL, 0.0, PCVCC_PERIOD, 1), fmi2Error);
  free(bytes);
  fmi2FreeInstance(ender);
  fmi2FreeInstance(c);
  fmi2FreeInstance(NULL);
  printf("%s: %d failures\n", PCVCC_FMU_MODEL_IDENTIFIER, failures);
  return failures ? 1 : 0;
}
