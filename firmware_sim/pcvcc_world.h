/* pcvcc_world.h: the simulated world around the controller, for the hand-written programs that
 * close the loop without a robot (the harness): the generated plant step and measurement, wired
 * to named buffers. Hand-written; includes only the runtime (and so the generated model). */
#ifndef PCVCC_WORLD_H
#define PCVCC_WORLD_H

#include "pcvcc_runtime.h"

PCVCC_STATIC_ASSERT(q_everywhere, PCVCC_PLANT_IN_Q_SIZE == PCVCC_STEP_IN_Q_SIZE &&
                    PCVCC_PLANT_OUT_Q_NEXT_SIZE == PCVCC_STEP_IN_Q_SIZE &&
                    PCVCC_MEASURE_IN_Q_SIZE == PCVCC_STEP_IN_Q_SIZE);
PCVCC_STATIC_ASSERT(omega_drives_plant, PCVCC_PLANT_IN_OMEGA_SIZE == PCVCC_STEP_OUT_OMEGA_SIZE);
PCVCC_STATIC_ASSERT(measure_is_a_point_pair, PCVCC_MEASURE_OUT_R_SIZE == PCVCC_PATH_OUT_R_P_SIZE &&
                    PCVCC_MEASURE_OUT_S_L_SIZE >= 2);

/* The true end-effector points r (6) [m] and left mount point s_l (3) [m] at configuration q.
 * Returns 0 or the generated function's status. */
int pcvcc_world_measure(const double *q, double *r, double *s_l, pcvcc_work *work);

/* q_next (nq): the configuration after omega (n_omega) [rad/s] is held for one period from q. */
int pcvcc_world_advance(const double *q, const double *omega, double *q_next, pcvcc_work *work);

#endif /* PCVCC_WORLD_H */
