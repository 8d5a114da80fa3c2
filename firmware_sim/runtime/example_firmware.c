/* example_firmware.c: the controller in a firmware main, as a board project would write it.
 *
 * It includes the runtime (pcvcc_runtime.h, which includes only the generated firmware header
 * pcvcc_model.h) and links the generated <name>_controller.c: nothing of tasks, paths, plants or
 * logs. Replace the three board functions with your drivers; the loop is the whole integration:
 *
 *   set the parameters once (checked then; a refused entry is named), then every period:
 *   read the sensors into the step's inputs, step, apply omega, wait for the next period.
 *
 * Here the "robot" is a few lines of simulation (servos that follow their command exactly, the
 * platform along its wheels' arcs), and the task holds both hands where they start for
 * EXAMPLE_PERIODS periods. Exit status (example_status): 0 every period healthy (no fault bit)
 * and the hands held within EXAMPLE_HOLD_M; 1 the parameters were refused; 2 a period was not
 * healthy (a fault bit, the hands farther off, or a step that failed).
 *
 * When it ends it reports what it did through EXAMPLE_REPORT: on a board, nothing (a firmware
 * has no console; define EXAMPLE_REPORT as your UART's); built on the host with
 * -DPCVCC_EXAMPLE_STDIO, one line on stdout each: the periods run, the largest tracking error,
 * the last fault word, and what the exit status means.
 *
 * Build (host):  cc -std=c99 -DPCVCC_EXAMPLE_STDIO -Igenerated/sim -Ifirmware_sim/runtime \
 *                   firmware_sim/runtime/example_firmware.c firmware_sim/runtime/pcvcc_runtime.c \
 *                   generated/sim/sim_controller.c -lm
 */
#include <math.h>
#include <string.h>

#include "pcvcc_runtime.h"

#define EXAMPLE_PERIODS 2000
#define EXAMPLE_HOLD_M 1e-6 /* the hands count as held within this of where they started [m] */

/* The exit status: how the run ended. */
typedef enum { EXAMPLE_HEALTHY = 0, EXAMPLE_PARAMS_REFUSED = 1, EXAMPLE_UNHEALTHY = 2 } example_status;

/* What the example did, for its report. */
typedef struct {
  example_status status;
  long periods;              /* periods stepped */
  casadi_real max_track_err; /* the largest |r_p - r| over them [m] */
  int fault;                 /* the last period's fault word (0: healthy) */
  int refused;               /* 1 + the first refused parameter entry (status EXAMPLE_PARAMS_REFUSED), else 0 */
  int step_failed;           /* a generated step returned non-zero */
} example_result;

#ifdef PCVCC_EXAMPLE_STDIO
#include <stdio.h>

/* The host's report: what ran, what came of it, what the exit status means. */
static void example_print(const example_result *r) {
  char words[256];
  (void)pcvcc_fault_words(r->fault, words, sizeof words);
  printf("example_firmware: %ld of %d periods of %g s (%s): max |r_p - r| %.3g m, last fault word %d (%s)\n",
         r->periods, EXAMPLE_PERIODS, (double)PCVCC_PERIOD, PCVCC_SINGLE_PRECISION ? "float" : "double",
         (double)r->max_track_err, r->fault, words);
  if (r->status == EXAMPLE_HEALTHY) {
    printf("exit status 0: every period healthy, the hands held within %g m of where they started\n",
           EXAMPLE_HOLD_M);
  } else if (r->status == EXAMPLE_PARAMS_REFUSED) {
    if (r->refused > 0) (void)pcvcc_param_words(r->refused - 1, words, sizeof words);
    printf("exit status 1: the parameters were refused (%s)\n",
           r->refused > 0 ? words : "the generated check failed");
  } else {
    printf("exit status 2: a period was not healthy (%s)\n",
           r->step_failed ? "a generated step failed" : "a fault bit raised, or the hands farther off than the hold");
  }
}
#define EXAMPLE_REPORT(result) example_print(&(result))
#endif

#ifndef EXAMPLE_REPORT
#define EXAMPLE_REPORT(result) ((void)(result)) /* a board without a console: the exit status says it */
#endif

/* the maths library at the controller's precision */
#if PCVCC_SINGLE_PRECISION
#define COS cosf
#define SIN sinf
#else
#define COS cos
#define SIN sin
#endif

/* ---- your board: replace these --------------------------------------------------------- */

static casadi_real robot_q[PCVCC_NQ]; /* nq: the simulated robot's configuration */

/* The encoders and the localiser into the step's inputs (fresh every period here: seq counts up). */
static void read_sensors(pcvcc_step_in *in, casadi_real t, long k) {
  in->t = t;
  memcpy(in->q, robot_q, sizeof in->q);
  in->seq = (casadi_real)(k + 1);
  in->age = -1; /* unknown: the configured delay */
}

/* The servos: exact velocity servos over one period, the platform along its wheels' arc. */
static void apply_command(const casadi_real *omega) {
  const casadi_real h = (casadi_real)PCVCC_PERIOD;
  const casadi_real dl = omega[0] * h, dr = omega[1] * h;
  const casadi_real ds = (casadi_real)PCVCC_WHEEL_RADIUS * (dl + dr) / 2;
  const casadi_real dmu = (casadi_real)(PCVCC_WHEEL_RADIUS / (2 * PCVCC_HALF_AXLE)) * (dr - dl);
  const casadi_real heading = robot_q[2] + dmu / 2;
  int i;
  robot_q[0] += ds * COS(heading);
  robot_q[1] += ds * SIN(heading);
  robot_q[2] += dmu;
  for (i = 0; i < PCVCC_N_OMEGA; ++i) robot_q[3 + i] += omega[i] * h;
}

/* A real firmware waits for its timer here. */
static void wait_for_next_period(void) {}

/* ---- the integration ------------------------------------------------------------------- */

static pcvcc_controller controller; /* parameters, memory, work: one static, no heap */
static pcvcc_memory scratch;        /* a memory the start's measurement writes and nobody keeps */

/* The example's run: the parameters set, the start measured, EXAMPLE_PERIODS periods stepped. */
static example_result run_example(void) {
  example_result r = {EXAMPLE_HEALTHY, 0, 0, 0, 0, 0};
  pcvcc_step_in in;
  pcvcc_step_out out;
  long k;
  int rc, i;

  memcpy(robot_q, pcvcc_default_q, sizeof robot_q);
  pcvcc_controller_init(&controller, PCVCC_SOLVER_TRACKING);
  rc = pcvcc_controller_set_params(&controller, pcvcc_default_params);
  if (rc != 0) { /* rc - 1 is the refused entry: pcvcc_param_words(rc - 1, ...) names it */
    r.status = EXAMPLE_PARAMS_REFUSED;
    r.refused = rc;
    return r;
  }

  /* the task: hold both hands where they start. Where they are comes from the step's own
     kinematics: one call on a copy of the memory, which the controller does not keep */
  pcvcc_step_in_defaults(&in);
  read_sensors(&in, 0, 0);
  if (pcvcc_step(controller.step, &in, controller.p, &controller.mem[controller.now], &scratch, &out,
                 &controller.work) != 0) {
    r.status = EXAMPLE_UNHEALTHY;
    r.step_failed = 1;
    return r;
  }
  for (i = 0; i < 6; ++i) in.r_p[i] = out.r[i];

  for (k = 0; k < EXAMPLE_PERIODS; ++k) {
    /* t in the controller's precision: no soft double on a single-precision FPU */
    read_sensors(&in, (casadi_real)k * (casadi_real)PCVCC_PERIOD, k);
    if (pcvcc_controller_step(&controller, &in, &out) != 0) {
      r.status = EXAMPLE_UNHEALTHY;
      r.step_failed = 1;
      return r;
    }
    r.periods = k + 1;
    r.fault = (int)out.fault;
    if (!(out.track_err <= r.max_track_err)) r.max_track_err = out.track_err; /* a NaN counts too */
    if (out.fault != 0 || !(out.track_err < (casadi_real)EXAMPLE_HOLD_M)) r.status = EXAMPLE_UNHEALTHY;
    apply_command(out.omega);
    wait_for_next_period();
  }
  return r;
}

int main(void) {
  const example_result r = run_example();
  EXAMPLE_REPORT(r);
  return (int)r.status;
}
