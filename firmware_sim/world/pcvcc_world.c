/* pcvcc_world.c: see pcvcc_world.h. The random generator is pcvcc/tasks/noise.py's: xoshiro256**
 * seeded by four splitmix64 outputs (stream k by outputs 4k + 1 .. 4k + 4), uniforms (next >> 11)
 * 2^-53, whole numbers a + ((next >> 32) (b - a + 1)) >> 32, normal deviates by Box-Muller. The
 * ages, dropouts and jitter are pcvcc/tasks/world.py's Sensors.read and World.advance. */
#include "pcvcc_world.h"

#include <math.h>
#include <string.h>

#define TWO_PI 6.283185307179586

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

#define GOLDEN 0x9E3779B97F4A7C15ULL
#define STREAM_NOISE 0
#define STREAM_EVENTS 1
#define STREAM_JITTER 2

static void seed(uint64_t s[4], uint64_t value, uint64_t stream) {
  int i;
  value += 4 * stream * GOLDEN;
  for (i = 0; i < 4; ++i) { /* splitmix64 */
    uint64_t z;
    value += GOLDEN;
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

static double uniform(uint64_t s[4]) { return (double)(next(s) >> 11) * 0x1.0p-53; }

/* a whole number uniform in a..b (a <= b) */
static long integer(uint64_t s[4], long a, long b) {
  return a + (long)(((next(s) >> 32) * (uint64_t)(b - a + 1)) >> 32);
}

static double normal(uint64_t s[4]) {
  const double u1 = uniform(s);
  const double u2 = uniform(s);
  return sqrt(-2.0 * log(1.0 - u1)) * cos(TWO_PI * u2);
}

/* periods from one dropout's start to the next: uniform in b + 1 .. 2N - b - 1 (mean N) */
static long dropout_interval(pcvcc_world *world) {
  const pcvcc_plant_spec *p = world->plant;
  return integer(world->events, p->dropout_max + 1, 2L * p->dropout_every - p->dropout_max - 1);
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
  seed(world->rng, (uint64_t)plant->seed, STREAM_NOISE);
  seed(world->events, (uint64_t)plant->seed, STREAM_EVENTS);
  seed(world->jitter, (uint64_t)plant->seed, STREAM_JITTER);
  world->dropout_next = plant->dropout_every > 0 ? dropout_interval(world) : -1;
  /* ... from the first wheel reading, without noise */
  if (sense(world, zero, first, odo, work)) return 1;
  memcpy(world->phi_prev, first + 3, sizeof world->phi_prev);
  return 0;
}

int pcvcc_world_read(pcvcc_world *world, double *q_meas, double *seq, double *age, pcvcc_sim_work *work) {
  const long slots = PCVCC_MAX_PLANT_DELAY + 1;
  const pcvcc_plant_spec *p = world->plant;
  double z[PCVCC_NQ], odo_next[3];
  double *reading = world->readings[world->taken % slots];
  const long period = world->taken;
  long number, drawn;
  int i, missing;
  /* one deviate per entry with noise, in q's order, every reading */
  for (i = 0; i < PCVCC_NQ; ++i)
    z[i] = p->w[PCVCC_W_NOISE + i] > 0 ? normal(world->rng) : 0.0;
  if (sense(world, z, reading, odo_next, work)) return 1;
  memcpy(world->odo, odo_next, sizeof world->odo);
  memcpy(world->phi_prev, reading + 3, sizeof world->phi_prev);
  world->taken++;
  if (p->dropout_every > 0 && period == world->dropout_next) {
    world->dropout_left = integer(world->events, p->dropout_min, p->dropout_max);
    world->dropout_next += dropout_interval(world);
  }
  missing = world->dropout_left > 0;
  if (missing) world->dropout_left--;
  drawn = p->age_max > p->age_min ? integer(world->events, p->age_min, p->age_max) : p->age_min;
  number = world->taken - drawn;
  if (number < 1) number = 1;
  /* a sensor does not go back in time; a dropout delivers the last reading again */
  if (world->last_number > 0 && (missing || number < world->last_number))
    number = world->last_number;
  else
    memcpy(world->last, world->readings[(number - 1) % slots], sizeof world->last);
  world->last_number = number;
  memcpy(q_meas, world->last, sizeof world->last);
  *seq = (double)number;
  *age = p->age_known ? (double)(world->taken - number) : -1.0;
  return 0;
}

int pcvcc_world_advance(pcvcc_world *world, const double *u, pcvcc_sim_work *work) {
  const pcvcc_plant_spec *p = world->plant;
  double q_next[PCVCC_NQ], v_next[PCVCC_N_OMEGA], h = PCVCC_PERIOD;
  int rc, i;
  memcpy(world->w, p->w, sizeof world->w);
  if (p->jitter > 0) {
    /* this period's true duration, and the servos' lag decay over it: the nominal one to the
       power of its share of h */
    double share;
    h = PCVCC_PERIOD * (1.0 + p->jitter * (2.0 * uniform(world->jitter) - 1.0));
    share = h / PCVCC_PERIOD;
    for (i = 0; i < PCVCC_N_OMEGA; ++i) world->w[PCVCC_W_LAG_HALF + i] = pow(p->w[PCVCC_W_LAG_HALF + i], share);
  }
  pcvcc_sim_clear_ports(work);
  work->arg[PCVCC_PLANT_IN_Q] = world->q;
  work->arg[PCVCC_PLANT_IN_V] = world->v;
  work->arg[PCVCC_PLANT_IN_U] = u;
  work->arg[PCVCC_PLANT_IN_W] = world->w;
  work->arg[PCVCC_PLANT_IN_H] = &h;
  work->res[PCVCC_PLANT_OUT_Q_NEXT] = q_next;
  work->res[PCVCC_PLANT_OUT_V_NEXT] = v_next;
  rc = pcvcc_plant(work->arg, work->res, work->iw, work->w, 0);
  memcpy(world->q, q_next, sizeof world->q);
  memcpy(world->v, v_next, sizeof world->v);
  world->periods++;
  world->t = p->jitter > 0 ? world->t + h : (double)world->periods * PCVCC_PERIOD;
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
