/* pcvcc_world.h: the simulated world around the controller, for the hand-written programs that
 * close the loop without a robot (the harness): one plant of the generated plant table, its servos,
 * sensors, noise and delay line (pcvcc/tasks/world.py is the same world in Python; the formulas
 * are the generated plant step and sensor, the noise generator and the delay line are written
 * here and there the same way, so that a seed gives the same run). Hand-written; includes only
 * the simulation runtime (pcvcc_tasks.h, and so the generated headers). */
#ifndef PCVCC_WORLD_H
#define PCVCC_WORLD_H

#include <stdint.h>

#include "pcvcc_tasks.h"

PCVCC_STATIC_ASSERT(q_everywhere, PCVCC_PLANT_IN_Q_SIZE == PCVCC_NQ && PCVCC_PLANT_OUT_Q_NEXT_SIZE == PCVCC_NQ &&
                    PCVCC_MEASURE_IN_Q_SIZE == PCVCC_NQ && PCVCC_SENSE_IN_Q_SIZE == PCVCC_NQ &&
                    PCVCC_SENSE_OUT_Q_MEAS_SIZE == PCVCC_NQ && PCVCC_SENSE_IN_Z_SIZE == PCVCC_NQ);
PCVCC_STATIC_ASSERT(commands_drive_servos, PCVCC_PLANT_IN_H_SIZE == 1 && PCVCC_PLANT_IN_U_SIZE == PCVCC_N_OMEGA &&
                    PCVCC_PLANT_IN_V_SIZE == PCVCC_N_OMEGA && PCVCC_PLANT_OUT_V_NEXT_SIZE == PCVCC_N_OMEGA);
PCVCC_STATIC_ASSERT(plant_data, PCVCC_PLANT_IN_W_SIZE == PCVCC_N_W && PCVCC_SENSE_IN_W_SIZE == PCVCC_N_W &&
                    PCVCC_W_NOISE_SIZE == PCVCC_NQ && PCVCC_W_LAG_HALF_SIZE == PCVCC_N_OMEGA);
PCVCC_STATIC_ASSERT(odometry, PCVCC_SENSE_IN_ODO_SIZE == 3 && PCVCC_SENSE_OUT_ODO_NEXT_SIZE == 3 &&
                    PCVCC_SENSE_IN_PHI_PREV_SIZE == 2);
PCVCC_STATIC_ASSERT(log_row, PCVCC_LOG_OUT_ROW_SIZE == PCVCC_LOG_N_COLUMNS && PCVCC_LOG_IN_Q_SIZE == PCVCC_NQ &&
                    PCVCC_LOG_IN_SL_SIZE == 2);
PCVCC_STATIC_ASSERT(measure_is_a_point_pair, PCVCC_MEASURE_OUT_R_SIZE == 6 && PCVCC_MEASURE_OUT_S_L_SIZE >= 2);

/* One run's world. */
typedef struct {
  const pcvcc_plant_spec *plant;                             /* the plant (generated table) */
  double q[PCVCC_NQ];                            /* nq: the true configuration */
  double v[PCVCC_N_OMEGA];                       /* n_omega: the servos' velocities [rad/s] */
  double odo[3];                                             /* 3: the dead-reckoned pose */
  double phi_prev[2];                                        /* 2: the previous wheel reading [rad] */
  double readings[PCVCC_MAX_PLANT_DELAY + 1][PCVCC_NQ]; /* (oldest age + 1) x nq: the delay line */
  double last[PCVCC_NQ];                                     /* nq: the reading delivered last ... */
  long last_number;                                          /* ... and its number (0: none yet) */
  long taken;                                                /* readings taken so far */
  long dropout_next;                                         /* the period the next dropout starts in */
  long dropout_left;                                         /* periods the current dropout still lasts */
  long periods;                                              /* periods advanced */
  double t;                                                  /* the true time now [s] */
  double w[PCVCC_N_W];                                       /* the plant's data over this period */
  uint64_t rng[4];                                           /* the noise generator's state (stream 0) */
  uint64_t events[4];                                        /* ... the ages' and dropouts' (stream 1) */
  uint64_t jitter[4];                                        /* ... the periods' jitter (stream 2) */
} pcvcc_world;

/* The world of `plant` with the robot at q0. Returns 0 or the generated sensor's status. */
int pcvcc_world_reset(pcvcc_world *world, const pcvcc_plant_spec *plant, const double *q0, pcvcc_sim_work *work);

/* A reading of the true state now (Sensors.read of pcvcc/tasks/world.py): delivers into q_meas (nq)
 * the reading its age old (the plant's delay, or drawn from its age range; the first until then;
 * during a dropout the last delivered), into *seq its number (from 1) and into *age its age
 * [periods] when the plant tells it, else -1. Returns 0 or the sensor's status. */
int pcvcc_world_read(pcvcc_world *world, double *q_meas, double *seq, double *age, pcvcc_sim_work *work);

/* The servos hold the command u (n_omega) [rad/s] for one period (of a jittered length when the
 * plant jitters; world->t is the true time after it). Returns 0 or the plant's status. */
int pcvcc_world_advance(pcvcc_world *world, const double *u, pcvcc_sim_work *work);

/* The true end-effector points r (6) [m] and left mount point s_l (3) [m] at configuration q.
 * Returns 0 or the generated function's status. */
int pcvcc_world_measure(const double *q, double *r, double *s_l, pcvcc_sim_work *work);

/* One log row (PCVCC_LOG_N_COLUMNS entries, in PCVCC_LOG_HEADER's order) by the generated row
 * writer: t, the true q, s as the step got it, the step's omega, the true r, r_p, the true s_l,
 * the step's active and fault (|r_p - r| is computed). Returns 0 or the function's status. */
int pcvcc_log_row_of(casadi_real t, const casadi_real *q, const casadi_real *s, const casadi_real *omega, const casadi_real *r,
                     const casadi_real *r_p, const casadi_real *s_l, const casadi_real *active, casadi_real fault, casadi_real *row,
                     pcvcc_sim_work *work);

#endif /* PCVCC_WORLD_H */
