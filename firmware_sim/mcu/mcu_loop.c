/* mcu_loop.c: a whole task closed loop on the target: the controller at the model's precision
 * (float on the Cortex-M4F), the robot simulated in double (mcu_world.h).
 *
 *   mcu_loop TASK LOG
 *
 * As a firmware does, the controller's parameters are set once (checked then), and every period
 * k = 0..N (t = k h), as run_python does: measure r(q) and the tracking error against the true
 * path (double), give the controller q, its own path's r_p, r_p' and r_p'' (at its precision, as
 * firmware would compute them) and a fresh seq, step, and let the plant hold omega for one
 * period. LOG: a header of four uint32 (magic "PCVL", periods, nq, n_omega), then per period
 * doubles: t, q (nq), omega (n_omega), |r_p - r|^2 [m^2] (no libm here), fault. Exit status 0, 2
 * for bad arguments or refused parameters, 3 when a generated function failed. */
#include <stdint.h>
#include <string.h>

#include "mcu_board.h"
#include "mcu_world.h"
#include "pcvcc_tasks.h"

#define MAGIC_LOG 0x4C564350u /* "PCVL" */
#define ROW_DOUBLES (1 + PCVCC_NQ + PCVCC_N_OMEGA + 2)
#define ROWS_PER_WRITE 32

/* Workspace: the true state (double), the controller (casadi_real) and its inputs. */
static double q[PCVCC_NQ], q_next[PCVCC_NQ];    /* nq: true configuration */
static double omega[PCVCC_N_OMEGA];             /* n_omega: command [rad/s] */
static double r[6], s_l[3];                     /* 6, 3: measurement [m] */
static double r_p[6], dr_p[6];                  /* 6, 6: true path */
static casadi_real p_c[PCVCC_NP];               /* np: the task's parameters */
static double rows[ROWS_PER_WRITE][ROW_DOUBLES];
static pcvcc_controller controller;
static pcvcc_step_in in;
static pcvcc_step_out out;
static pcvcc_sim_work sim;

static int fail(const char *what) {
  mcu_print("mcu_loop: error: ");
  mcu_print(what);
  mcu_print("\n");
  return 2;
}

int mcu_main(void) {
  char args[512], *task_name, *log_name;
  const pcvcc_task *task;
  uint32_t header[4];
  long log, k;
  int i, used = 0;

  if (mcu_args(args, sizeof args) != 0) return fail("command line too long");
  task_name = strchr(args, ' '); /* past the program's name */
  if (!task_name) return fail("usage: mcu_loop TASK LOG");
  ++task_name;
  log_name = strchr(task_name, ' ');
  if (!log_name) return fail("usage: mcu_loop TASK LOG");
  *log_name++ = '\0';
  task = pcvcc_find_task(task_name);
  if (!task) return fail("unknown task");
  if (mcu_world_start(task_name, q, PCVCC_NQ) != PCVCC_NQ) return fail("the world model does not fit the controller's");
  pcvcc_controller_init(&controller, task->solver);
  for (i = 0; i < PCVCC_NP; ++i) p_c[i] = (casadi_real)task->p[0][i];
  if (pcvcc_controller_set_params(&controller, p_c) != 0) return fail("the task's parameters are refused");
  log = mcu_open(log_name, "wb");
  if (log < 0) return fail("cannot write the log");
  header[0] = MAGIC_LOG;
  header[1] = (uint32_t)(task->steps + 1);
  header[2] = PCVCC_NQ;
  header[3] = PCVCC_N_OMEGA;
  if (mcu_write(log, header, sizeof header) != 0) return fail("cannot write the log");
  pcvcc_step_in_defaults(&in);
  for (k = 0; k <= task->steps; ++k) {
    double t = (double)k * PCVCC_PERIOD, err = 0.0, *row = rows[used];
    if (mcu_world_measure(q, r, s_l) != 0 || mcu_world_path(task_name, t, r_p, dr_p) != 0) return 3;
    for (i = 0; i < 6; ++i) err += (r_p[i] - r[i]) * (r_p[i] - r[i]);
    for (i = 0; i < PCVCC_NQ; ++i) in.q[i] = (casadi_real)q[i];
    in.t = (casadi_real)t;
    in.seq = (casadi_real)(k + 1); /* a fresh measurement every period ... */
    in.hold = 1;                   /* ... and a command for one period */
    if (pcvcc_path_at(task->path, in.t, in.r_p, in.dr_p, in.ddr_p, &sim) != 0) return 3;
    if (pcvcc_controller_step(&controller, &in, &out) != 0) return 3;
    for (i = 0; i < PCVCC_N_OMEGA; ++i) omega[i] = (double)out.omega[i];
    row[0] = t;
    memcpy(row + 1, q, sizeof q);
    memcpy(row + 1 + PCVCC_NQ, omega, sizeof omega);
    row[ROW_DOUBLES - 2] = err;
    row[ROW_DOUBLES - 1] = (double)out.fault;
    if (++used == ROWS_PER_WRITE || k == task->steps) {
      if (mcu_write(log, rows, (size_t)used * sizeof rows[0]) != 0) return fail("cannot write the log");
      used = 0;
    }
    if (k < task->steps) {
      if (mcu_world_advance(q, omega, q_next) != 0) return 3;
      memcpy(q, q_next, sizeof q);
    }
  }
  mcu_close(log);
  return 0;
}
