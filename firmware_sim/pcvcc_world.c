/* pcvcc_world.c: see pcvcc_world.h. The noise generator is pcvcc/tasks/noise.py's: xoshiro256**
 * seeded by four splitmix64 outputs, normal deviates by Box-Muller from (next >> 11) 2^-53. */
#include "pcvcc_world.h"

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static void seed(uint64_t s[4], uint64_t value) {
  int i;
  for (i = 0; i < 4; ++i) { /* splitmix64 */
    uint64_t z;
    value += 0x9E3779B97F4A7C15ULL;
    z = value;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    s[i] = z ^ (z >> 31);
  }
}

static uint64_t next(uint64_t s[4]) {
  const uint64_t result = rotl(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}

static double normal(uint64_t s[4]) {
  const double u1 = (double)(next(s) >> 11) * 0x1.0p-53;
  const double u2 = (double)(next(s) >> 11) * 0x1.0p-53;
  return sqrt(-2.0 * log(1.0 - u1)) * cos(TWO_PI * u2);
}

/* The generated sensor: q_meas and odo_next from the true q, the deviates z and phi_prev. */
static int sense(pcvcc_world *world, const double *z, double *q_meas, double *odo_next, pcvcc_sim_work *work) {
  pcvcc_sim_clear_ports(work);
  work->arg[PCVCC_SENSE_IN_Q] = world->q;
  work->arg[PCVCC_SENSE_IN_Z] = z;
  work->arg[PCVCC_SENSE_IN_ODO] = world->odo;
  work->arg[PCVCC_SENSE_IN_PHI_PREV] = world->phi_prev;
  work->arg[PCVCC_SENSE_IN_W] = world->plant->w;
  work->res[PCVCC_SENSE_OUT_Q_MEAS] = q_meas;
  work->res[PCVCC_SENSE_OUT_ODO_NEXT] = odo_next;
  return pcvcc_sense(work->arg, work->res, work->iw, work->w, 0);
}

int pcvcc_world_reset(pcvcc_world *world, const pcvcc_plant_spec *plant, const double *q0, pcvcc_sim_work *work) {
  double zero[PCVCC_NQ], first[PCVCC_NQ], odo[3];
  memset(world, 0, sizeof *world);
  memset(zero, 0, sizeof zero);
  world->plant = plant;
  memcpy(world->q, q0, sizeof world->q);
  memcpy(world->odo, q0, sizeof world->odo); /* odometry starts at the true pose ... */
  memcpy(world->phi_prev, q0 + 3, sizeof world->phi_prev);
  seed(world->rng, (uint64_t)plant->seed);
  /* ... from the first wheel reading, without noise */
  if (sense(world, zero, first, odo, work)) return 1;
  memcpy(world->phi_prev, first + 3, sizeof world->phi_prev);
  return 0;
}

int pcvcc_world_read(pcvcc_world *world, double *q_meas, double *seq, pcvcc_sim_work *work) {
  const long slots = PCVCC_MAX_PLANT_DELAY + 1;
  double z[PCVCC_NQ], odo_next[3];
  double *reading = world->readings[world->taken % slots];
  long delivered;
  int i;
  /* one deviate per entry with noise, in q's order, every reading */
  for (i = 0; i < PCVCC_NQ; ++i)
    z[i] = world->plant->w[PCVCC_W_NOISE + i] > 0 ? normal(world->rng) : 0.0;
  if (sense(world, z, reading, odo_next, work)) return 1;
  memcpy(world->odo, odo_next, sizeof world->odo);
  memcpy(world->phi_prev, reading + 3, sizeof world->phi_prev);
  world->taken++;
  delivered = world->taken - world->plant->delay;
  if (delivered < 1) delivered = 1;
  memcpy(q_meas, world->readings[(delivered - 1) % slots], sizeof world->readings[0]);
  *seq = (double)delivered;
  return 0;
}

int pcvcc_world_advance(pcvcc_world *world, const double *u, pcvcc_sim_work *work) {
  double q_next[PCVCC_NQ], v_next[PCVCC_N_OMEGA];
  int rc;
  pcvcc_sim_clear_ports(work);
  work->arg[PCVCC_PLANT_IN_Q] = world->q;
  work->arg[PCVCC_PLANT_IN_V] = world->v;
  work->arg[PCVCC_PLANT_IN_U] = u;
  work->arg[PCVCC_PLANT_IN_W] = world->plant->w;
  work->res[PCVCC_PLANT_OUT_Q_NEXT] = q_next;
  work->res[PCVCC_PLANT_OUT_V_NEXT] = v_next;
  rc = pcvcc_plant(work->arg, work->res, work->iw, work->w, 0);
  memcpy(world->q, q_next, sizeof world->q);
  memcpy(world->v, v_next, sizeof world->v);
  return rc;
}

int pcvcc_world_measure(const double *q, double *r, double *s_l, pcvcc_sim_work *work) {
  pcvcc_sim_clear_ports(work);
  work->arg[PCVCC_MEASURE_IN_Q] = q;
  work->res[PCVCC_MEASURE_OUT_R] = r;
  work->res[PCVCC_MEASURE_OUT_S_L] = s_l;
  return pcvcc_measure(work->arg, work->res, work->iw, work->w, 0);
}

int pcvcc_log_row_of(casadi_real t, const casadi_real *q, const casadi_real *s, const casadi_real *omega, const casadi_real *r,
                     const casadi_real *r_p, const casadi_real *s_l, const casadi_real *active, casadi_real fault, casadi_real *row,
                     pcvcc_sim_work *work) {
  pcvcc_sim_clear_ports(work);
  work->arg[PCVCC_LOG_IN_T] = &t;
  work->arg[PCVCC_LOG_IN_Q] = q;
  work->arg[PCVCC_LOG_IN_S] = s;
  work->arg[PCVCC_LOG_IN_OMEGA] = omega;
  work->arg[PCVCC_LOG_IN_R] = r;
  work->arg[PCVCC_LOG_IN_R_P] = r_p;
  work->arg[PCVCC_LOG_IN_SL] = s_l;
  work->arg[PCVCC_LOG_IN_ACTIVE] = active;
  work->arg[PCVCC_LOG_IN_FAULT] = &fault;
  work->res[PCVCC_LOG_OUT_ROW] = row;
  return pcvcc_log_row(work->arg, work->res, work->iw, work->w, 0);
}
