/* A C importer of the FMI 3.0 FMU's binary for valgrind (test_fmu_memory.py): two live instances,
 * arrays set and read whole, steps of 1, 0.5 and 1.5 ms, rolled back with get / set / serialized
 * states, a NaN that stops the robot and the run goes on, the same NaN ending the run of an
 * on_fault = end instance that may return early (terminateSimulation, earlyReturn at the fault's
 * instant), stubs that refuse, terminate, reset and free. Linked with the FMU's sources/ (fmu3.c,
 * the core and the generated C). Exit status 0 when every call returned what it should. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "pcvcc_fmu.h"

static int failures = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
  printf("[%s] %d %s: %s\n", env ? (const char *)env : "?", (int)status, category ? category : "",
         message ? message : "");
}

static void expect(const char *what, int got, int want) {
  if (got != want) {
    printf("FAIL %s: status %d, expected %d\n", what, got, want);
    failures++;
  }
}

static fmi3Instance started(const char *name, fmi3Int64 on_fault, fmi3Boolean early) {
  const fmi3ValueReference vr_task = PCVCC_FMU_VR_TASK, vr_on_fault = PCVCC_FMU_VR_ON_FAULT;
  const fmi3Int64 task = 1;
  fmi3Instance c = fmi3InstantiateCoSimulation(name, PCVCC_FMU_GUID, "", fmi3False, fmi3True, fmi3False, early, NULL,
                                               0, (fmi3InstanceEnvironment)name, logger, NULL);
  if (!c) return NULL;
  expect("enter", fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK);
  expect("task", fmi3SetInt64(c, &vr_task, 1, &task, 1), fmi3OK);
  expect("on_fault", fmi3SetInt64(c, &vr_on_fault, 1, &on_fault, 1), fmi3OK);
  expect("task as Int32 is refused", fmi3SetInt32(c, &vr_task, 1, (const fmi3Int32 *)&task, 1), fmi3Error);
  expect("exit", fmi3ExitInitializationMode(c), fmi3OK);
  return c;
}

static fmi3Status step(fmi3Instance c, double t, double h, fmi3Boolean *terminate, fmi3Boolean *early, double *last) {
  fmi3Boolean event = fmi3False;
  return fmi3DoStep(c, t, h, fmi3True, &event, terminate, early, last);
}

int main(void) {
  const fmi3ValueReference vr_q = PCVCC_FMU_VR_Q, vr_omega = PCVCC_FMU_VR_OMEGA, vr_seq = PCVCC_FMU_VR_SEQ,
                           vr_fault = PCVCC_FMU_VR_FAULT;
  fmi3Float64 q[PCVCC_FMU_N_Q], omega[PCVCC_FMU_N_OMEGA], again[PCVCC_FMU_N_OMEGA], t = 0.0, last = 0.0;
  fmi3Int32 seq, fault;
  fmi3Boolean terminate = fmi3False, early = fmi3False;
  fmi3FMUState state = NULL, restored = NULL;
  fmi3Byte *bytes;
  size_t size = 0;
  fmi3Instance c, ender;
  int n;

  expect("wrong token", fmi3InstantiateCoSimulation("x", "{nope}", "", 0, 1, 0, 0, NULL, 0, NULL, logger, NULL) == NULL,
         1);
  expect("no model exchange", fmi3InstantiateModelExchange("x", PCVCC_FMU_GUID, "", 0, 1, NULL, logger) == NULL, 1);
  c = started("driver", 0, fmi3False);
  ender = started("ender", PCVCC_FMU_ON_FAULT_END, fmi3True);
  if (!c || !ender) return 1;
  expect("get q (an array)", fmi3GetFloat64(c, &vr_q, 1, q, PCVCC_FMU_N_Q), fmi3OK);
  expect("get q short", fmi3GetFloat64(c, &vr_q, 1, q, PCVCC_FMU_N_Q - 1), fmi3Error);
  for (n = 0; n < 200; ++n) {
    q[0] += 1e-5;
    seq = n + 1;
    expect("set q", fmi3SetFloat64(c, &vr_q, 1, q, PCVCC_FMU_N_Q), fmi3OK);
    expect("set seq", fmi3SetInt32(c, &vr_seq, 1, &seq, 1), fmi3OK);
    expect("step", step(c, t, PCVCC_PERIOD, &terminate, &early, &last), fmi3OK);
    expect("set q (ender)", fmi3SetFloat64(ender, &vr_q, 1, q, PCVCC_FMU_N_Q), fmi3OK);
    expect("step (ender)", step(ender, t, PCVCC_PERIOD, &terminate, &early, &last), fmi3OK);
    t += PCVCC_PERIOD;
  }
  expect("a half-period step", step(c, t, 0.5 * PCVCC_PERIOD, &terminate, &early, &last), fmi3OK);
  t += 0.5 * PCVCC_PERIOD;
  expect("a 1.5-period step", step(c, t, 1.5 * PCVCC_PERIOD, &terminate, &early, &last), fmi3OK);
  t += 1.5 * PCVCC_PERIOD;
  expect("reached its end", fabs(last - t) < 1e-12 && !terminate && !early, 1);
  expect("get state", fmi3GetFMUState(c, &state), fmi3OK);
  expect("size", fmi3SerializedFMUStateSize(c, state, &size), fmi3OK);
  bytes = (fmi3Byte *)malloc(size);
  expect("serialize", fmi3SerializeFMUState(c, state, bytes, size), fmi3OK);
  seq = 500; /* a fresh measurement for the next step (the state keeps the previous seq) */
  expect("set seq", fmi3SetInt32(c, &vr_seq, 1, &seq, 1), fmi3OK);
  expect("10-period step", step(c, t, 10 * PCVCC_PERIOD, &terminate, &early, &last), fmi3OK);
  expect("omega", fmi3GetFloat64(c, &vr_omega, 1, omega, PCVCC_FMU_N_OMEGA), fmi3OK);
  expect("deserialize", fmi3DeserializeFMUState(c, bytes, size, &restored), fmi3OK);
  expect("set restored", fmi3SetFMUState(c, restored), fmi3OK);
  expect("set seq", fmi3SetInt32(c, &vr_seq, 1, &seq, 1), fmi3OK);
  expect("10-period step again", step(c, t, 10 * PCVCC_PERIOD, &terminate, &early, &last), fmi3OK);
  expect("omega again", fmi3GetFloat64(c, &vr_omega, 1, again, PCVCC_FMU_N_OMEGA), fmi3OK);
  expect("same omega", memcmp(omega, again, sizeof omega) == 0, 1);
  t += 10 * PCVCC_PERIOD;
  q[0] = NAN;
  expect("set nan", fmi3SetFloat64(c, &vr_q, 1, q, PCVCC_FMU_N_Q), fmi3Warning);
  seq = 1000;
  expect("set seq", fmi3SetInt32(c, &vr_seq, 1, &seq, 1), fmi3OK);
  expect("nan step", step(c, t, PCVCC_PERIOD, &terminate, &early, &last), fmi3Warning);
  expect("fault", fmi3GetInt32(c, &vr_fault, 1, &fault, 1), fmi3OK);
  expect("fault is input", fault & PCVCC_FAULT_INPUT, PCVCC_FAULT_INPUT);
  expect("the run goes on", !terminate, 1);
  t = 200 * PCVCC_PERIOD;
  expect("set nan (ender)", fmi3SetFloat64(ender, &vr_q, 1, q, PCVCC_FMU_N_Q), fmi3Warning);
  expect("nan step (ender)", step(ender, t, 3 * PCVCC_PERIOD, &terminate, &early, &last), fmi3OK);
  expect("terminateSimulation", terminate == fmi3True, 1);
  expect("early return at the fault's instant", early == fmi3True && fabs(last - t) < 1e-12, 1);
  expect("step after the end", step(ender, last, PCVCC_PERIOD, &terminate, &early, &last), fmi3Error);
  expect("terminate (ender)", fmi3Terminate(ender), fmi3OK);
  expect("a stub", fmi3EnterEventMode(c), fmi3Error);
  expect("another", fmi3GetDirectionalDerivative(c, NULL, 0, NULL, 0, NULL, 0, NULL, 0), fmi3Error);
  expect("no Boolean variables", fmi3GetBoolean(c, &vr_q, 1, &terminate, 1), fmi3Error);
  expect("free state", fmi3FreeFMUState(c, &state), fmi3OK);
  expect("free restored", fmi3FreeFMUState(c, &restored), fmi3OK);
  expect("terminate", fmi3Terminate(c), fmi3OK);
  expect("reset", fmi3Reset(c), fmi3OK);
  free(bytes);
  fmi3FreeInstance(ender);
  fmi3FreeInstance(c);
  fmi3FreeInstance(NULL);
  printf("%s: %d failures\n", PCVCC_FMU_MODEL_IDENTIFIER, failures);
  return failures ? 1 : 0;
}
