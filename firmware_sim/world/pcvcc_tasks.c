/* pcvcc_tasks.c: see pcvcc_tasks.h. */
#include "pcvcc_tasks.h"

#include <string.h>

PCVCC_STATIC_ASSERT(path_feeds_step, PCVCC_PATH_IN_T_SIZE == 1 && PCVCC_PATH_OUT_R_P_SIZE == 6 &&
                    PCVCC_PATH_OUT_DR_P_SIZE == 6 && PCVCC_PATH_OUT_DDR_P_SIZE == 6);

void pcvcc_sim_clear_ports(pcvcc_sim_work *work) {
  memset(work->arg, 0, sizeof work->arg);
  memset(work->res, 0, sizeof work->res);
}

const pcvcc_task *pcvcc_find_task(const char *name) {
  int i;
  for (i = 0; i < PCVCC_N_TASKS; ++i)
    if (strcmp(pcvcc_tasks[i].name, name) == 0) return &pcvcc_tasks[i];
  return NULL;
}

int pcvcc_find_scheme(const char *name) {
  int i;
  for (i = 0; i < PCVCC_N_SCHEMES; ++i)
    if (strcmp(pcvcc_scheme_names[i], name) == 0) return i;
  return -1;
}

const pcvcc_plant_spec *pcvcc_find_plant(const char *name) {
  int i;
  for (i = 0; i < PCVCC_N_PLANTS; ++i)
    if (strcmp(pcvcc_plants[i].name, name) == 0) return &pcvcc_plants[i];
  return NULL;
}

int pcvcc_path_at(pcvcc_function path, casadi_real t, casadi_real *r_p, casadi_real *dr_p, casadi_real *ddr_p,
                  pcvcc_sim_work *work) {
  pcvcc_sim_clear_ports(work);
  work->arg[PCVCC_PATH_IN_T] = &t;
  work->res[PCVCC_PATH_OUT_R_P] = r_p;
  work->res[PCVCC_PATH_OUT_DR_P] = dr_p;
  work->res[PCVCC_PATH_OUT_DDR_P] = ddr_p;
  return path(work->arg, work->res, work->iw, work->w, 0);
}
