/* plant_fmu.h: the plant FMU's core: the simulated world of the harness (pcvcc_world.h: the generated
 * plant step, sensor and delay line, the same noise generator) as an FMI 2.0 / 3.0 Co-Simulation
 * model, under the same wrappers as the controller's FMU (fmu2.c, fmu3.c, fmu_common.c: one FMI
 * runtime, a model per FMU). Everything about the model comes from the rendered plant_fmu_config.h
 * (codegen/plant_fmu_layout.py). Hand-written; includes only the world and the generated headers.
 *
 * A sampled plant. Its settings (the delay or age range, age_known, dropouts, jitter, seed, servo lag,
 * velocity and acceleration limits, slip, encoders, noise, odometry, the start configuration q0) are
 * fixed parameters, each checked when it is set (a NaN or a value outside its declared range: Error
 * with a message, the previous value kept) and together on leaving initialization mode (age_min <=
 * age_max, a dropout shorter than its interval). Leaving initialization mode resets the world at q0
 * and takes the first reading: the outputs are then the true state, the hand points r(q) and the
 * reading with its sequence number and age, and during initialization mode they are what that
 * reading will be, but for seq, 0 there: the reading is delivered when the run starts (a controller
 * FMU that arms its stale check at the first change of seq so sees the harness's sequence).
 *
 * The servos take their command half a period after the controller's sample instant: a doStep from
 * t_c to t_c + H advances the world one period, the command input held, at every actuation instant
 * t = (k + 1/2) h in [t_c, t_c + H) (PCVCC_FMU_TIME_TOLERANCE as the controller's FMU), then takes
 * the next reading; the world's first period is [0, h] (k >= 0: a master that starts before t = 0
 * sees the first reading until then). So a Jacobi master (libcosim, fmpy's SSP), which hands each FMU the others'
 * outputs of the previous communication point, closes the harness's loop at a step of h / 2: the
 * controller steps at t_k on the reading taken at t_k, and its command drives the period [t_k,
 * t_k+1] (firmware_sim/harness.c's read, step, advance). At a step of h it drives the next period:
 * one period of loop delay more. A plant with jitter integrates each period over its drawn length;
 * the FMU's time stays on the nominal grid.
 */
#ifndef PCVCC_PLANT_FMU_H
#define PCVCC_PLANT_FMU_H

#include <stddef.h>

#include "fmu_types.h"
#include "pcvcc_world.h"

typedef enum {
  PF_F_TIME, PF_F_OMEGA, PF_F_Q0, PF_F_AGE_MIN, PF_F_AGE_MAX, PF_F_AGE_KNOWN, PF_F_DROPOUT_EVERY, PF_F_DROPOUT_MIN,
  PF_F_DROPOUT_MAX, PF_F_JITTER, PF_F_SEED, PF_F_LAG, PF_F_VEL_LIMIT, PF_F_ACCEL, PF_F_SLIP, PF_F_ENC_RES, PF_F_NOISE,
  PF_F_ODOMETRY, PF_F_Q, PF_F_V, PF_F_R, PF_F_Q_MEAS, PF_F_SEQ, PF_F_AGE
} plant_field;

typedef struct {
  const char *name;    /* its name in modelDescription.xml */
  fmu_type type;
  plant_field field;   /* where it lives */
  int offset;          /* its first entry there */
  int count;           /* its entries: > 1 for an FMI 3.0 array */
  fmu_access access;
  double min, max;     /* its declared range (every entry; Integers too) */
  const char *allowed; /* the range in words, for messages */
} plant_variable;

#include "plant_fmu_config.h"

extern const plant_variable plant_variables[PCVCC_FMU_N_VARIABLES];

/* Settings: the command input and the plant's parameters. */
typedef struct {
  double omega[PCVCC_N_OMEGA];     /* the servos' commands [rad/s] */
  double q0[PCVCC_NQ];             /* the start configuration */
  double jitter;                   /* each period's true length is uniform in (1 +- jitter) h */
  double lag[PCVCC_N_OMEGA];       /* each servo's first-order lag tau [s] (0: none) */
  double vel_limit[PCVCC_N_OMEGA]; /* each servo's velocity saturation [rad/s] (1e300: none) */
  double accel[PCVCC_N_OMEGA];     /* each servo's acceleration limit [rad/s^2] (0: none) */
  double slip;                     /* the platform moves with (1 - slip) of its wheel rates */
  double enc_res[PCVCC_NQ];        /* encoder resolution of each entry of q (0: exact) */
  double noise[PCVCC_NQ];          /* standard deviation of the noise on each entry of q */
  int age_min, age_max;            /* each reading is age_min..age_max periods old */
  int age_known;                   /* 1: the reading's age is output (else -1) */
  int dropout_every, dropout_min, dropout_max; /* readings missing dropout_min..max periods about every ... */
  int seed;                        /* of the noise generator */
  int odometry;                    /* 1: the pose reading is dead-reckoned from the wheels */
} plant_settings;

typedef struct {
  double time;          /* the FMU's time [s]: where the last doStep ended */
  double k_next;        /* the next actuation instant's index: t = (k_next + 1/2) h */
  int ended;            /* always 0: the plant does not end a run (the wrappers ask) */
  pcvcc_plant_spec spec; /* the plant the parameters make (pcvcc_world.h) */
  pcvcc_world world;    /* its world; world.plant is re-pointed at spec before each use */
} plant_dynamics;

typedef struct {
  double q[PCVCC_NQ];      /* the true configuration */
  double v[PCVCC_N_OMEGA]; /* the servos' velocities [rad/s] */
  double r[6];             /* the true hand points [m] */
  double q_meas[PCVCC_NQ]; /* the reading delivered */
  double age;              /* its age [periods] (-1: not told) */
  int seq;                 /* its number, from 1 */
} plant_outputs;

typedef struct {
  fmu_phase phase;
  plant_settings set;
  plant_dynamics dyn;
  plant_outputs out;
} fmu_state;

typedef struct {
  fmu_emit_fn emit;
  fmu_alloc_fn alloc;
  fmu_free_fn release;
  void *env;
  char name[128];
  unsigned categories;
  fmu_state st;
  pcvcc_sim_work sim;
} fmu_core;

#define FMU_SERIAL_TAG "pcvcc-plant-fmu-state-1" /* a serialized plant state (fmu_api.h) */

#include "fmu_api.h"

#endif /* PCVCC_PLANT_FMU_H */
