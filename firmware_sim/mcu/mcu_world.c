/* mcu_world.c: mcu_world.h over the double model's generated plant and paths (pcvcc_world.h). */
#include <string.h>

#include "mcu_world.h"
#include "pcvcc_world.h"

static pcvcc_sim_work world_work; /* the world's own work memory, apart from the controller's */
static pcvcc_world world;         /* the ideal plant (the plant table's first): exact servos and sensors */

int mcu_world_start(const char *task, double *q0, int nq_max) {
  const pcvcc_task *t = pcvcc_find_task(task);
  if (!t || nq_max < PCVCC_NQ) return -1;
  memcpy(q0, t->q0, sizeof t->q0);
  if (pcvcc_world_reset(&world, &pcvcc_plants[0], t->q0, &world_work) != 0) return -1;
  return PCVCC_NQ;
}

int mcu_world_measure(const double *q, double *r, double *s_l) {
  return pcvcc_world_measure(q, r, s_l, &world_work);
}

int mcu_world_advance(const double *q, const double *omega, double *q_next) {
  int rc;
  memcpy(world.q, q, sizeof world.q);
  rc = pcvcc_world_advance(&world, omega, &world_work);
  memcpy(q_next, world.q, sizeof world.q);
  return rc;
}

int mcu_world_path(const char *task, double t, double *r_p, double *dr_p) {
  const pcvcc_task *found = pcvcc_find_task(task);
  double ddr_p[6];
  if (!found) return -1;
  return pcvcc_path_at(found->path, t, r_p, dr_p, ddr_p, &world_work);
}
