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
 * EXAMPLE_PERIODS periods. Exit status: 0 when every period was healthy and the hands stayed
 * within 1 um; 1 when the parameters were refused; 2 otherwise.
 *
 * Build (host):  cc -std=c99 -Igenerated/sim -Ifirmware_sim/runtime firmware_sim/runtime/example_firmware.c \
 *                   firmware_sim/runtime/pcvcc_runtime.c generated/sim/sim_controller.c -lm
 */
#include <math.h>
#include <string.h>

#include "pcvcc_runtime.h"

#define EXAMPLE_PERIODS 2000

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

int main(void) {
  pcvcc_step_in in;
  pcvcc_step_out out;
  casadi_real hands[6];
  long k;
  int rc, i, healthy = 1;

  memcpy(robot_q, pcvcc_default_q, sizeof robot_q);
  pcvcc_controller_init(&controller, PCVCC_SOLVER_TRACKING);
  rc = pcvcc_controller_set_params(&controller, pcvcc_default_params);
  if (rc != 0) return 1; /* rc - 1 is the refused entry: pcvcc_param_words(rc - 1, ...) names it */

  /* the task: hold both hands where they start. Where they are comes from the step's own
     kinematics: one call on a copy of the memory, which the controller does not keep */
  pcvcc_step_in_defaults(&in);
  read_sensors(&in, 0, 0);
  if (pcvcc_step(controller.step, &in, controller.p, &controller.mem[controller.now], &scratch, &out,
                 &controller.work) != 0)
    return 2;
  memcpy(hands, out.r, sizeof hands);
  for (i = 0; i < 6; ++i) in.r_p[i] = hands[i];

  for (k = 0; k < EXAMPLE_PERIODS; ++k) {
    read_sensors(&in, (casadi_real)((double)k * PCVCC_PERIOD), k);
    if (pcvcc_controller_step(&controller, &in, &out) != 0) return 2;
    if (out.fault != 0 || !(out.track_err < (casadi_real)1e-6)) healthy = 0;
    apply_command(out.omega);
    wait_for_next_period();
  }
  return healthy ? 0 : 2;
}
