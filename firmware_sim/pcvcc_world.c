/* pcvcc_world.c: see pcvcc_world.h. */
#include "pcvcc_world.h"

int pcvcc_world_measure(const double *q, double *r, double *s_l, pcvcc_work *work) {
  pcvcc_clear_ports(work);
  work->arg[PCVCC_MEASURE_IN_Q] = q;
  work->res[PCVCC_MEASURE_OUT_R] = r;
  work->res[PCVCC_MEASURE_OUT_S_L] = s_l;
  return pcvcc_measure(work->arg, work->res, work->iw, work->w, 0);
}

int pcvcc_world_advance(const double *q, const double *omega, double *q_next, pcvcc_work *work) {
  pcvcc_clear_ports(work);
  work->arg[PCVCC_PLANT_IN_Q] = q;
  work->arg[PCVCC_PLANT_IN_OMEGA] = omega;
  work->res[PCVCC_PLANT_OUT_Q_NEXT] = q_next;
  return pcvcc_plant(work->arg, work->res, work->iw, work->w, 0);
}
