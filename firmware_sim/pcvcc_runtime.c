/* pcvcc_runtime.c: see pcvcc_runtime.h. */
#include "pcvcc_runtime.h"

#include <string.h>

void pcvcc_clear_ports(pcvcc_work *work) {
  int i;
  for (i = 0; i < PCVCC_MAX_SZ_ARG; ++i) work->arg[i] = NULL;
  for (i = 0; i < PCVCC_MAX_SZ_RES; ++i) work->res[i] = NULL;
}

void pcvcc_memory_reset(pcvcc_memory *mem) { memset(mem, 0, sizeof *mem); }

int pcvcc_step(pcvcc_function step, const pcvcc_step_in *in, const pcvcc_memory *mem, pcvcc_memory *next,
               pcvcc_step_out *out, pcvcc_work *work) {
  pcvcc_clear_ports(work);
  work->arg[PCVCC_STEP_IN_T] = &in->t;
  work->arg[PCVCC_STEP_IN_Q] = in->q;
  work->arg[PCVCC_STEP_IN_S] = mem->s;
  work->arg[PCVCC_STEP_IN_R_P] = in->r_p;
  work->arg[PCVCC_STEP_IN_DR_P] = in->dr_p;
  work->arg[PCVCC_STEP_IN_P] = in->p;
  work->arg[PCVCC_STEP_IN_SEQ] = &in->seq;
  work->arg[PCVCC_STEP_IN_HOLD] = &in->hold;
  work->arg[PCVCC_STEP_IN_MEM] = mem->mem;
  work->res[PCVCC_STEP_OUT_OMEGA] = out->omega;
  work->res[PCVCC_STEP_OUT_S_NEXT] = next->s;
  work->res[PCVCC_STEP_OUT_MEM_NEXT] = next->mem;
  work->res[PCVCC_STEP_OUT_FAULT] = &out->fault;
  work->res[PCVCC_STEP_OUT_TRACK_ERR] = &out->track_err;
  work->res[PCVCC_STEP_OUT_ACTIVE] = out->active;
  work->res[PCVCC_STEP_OUT_R] = out->r;
  work->res[PCVCC_STEP_OUT_S_L] = out->s_l;
  return step(work->arg, work->res, work->iw, work->w, 0);
}

int pcvcc_path_at(pcvcc_function path, casadi_real t, casadi_real *r_p, casadi_real *dr_p, pcvcc_work *work) {
  pcvcc_clear_ports(work);
  work->arg[PCVCC_PATH_IN_T] = &t;
  work->res[PCVCC_PATH_OUT_R_P] = r_p;
  work->res[PCVCC_PATH_OUT_DR_P] = dr_p;
  return path(work->arg, work->res, work->iw, work->w, 0);
}

/* Appends text to buf at *used, keeping the terminator; stops when buf is full. */
static void append(char *buf, size_t size, size_t *used, const char *text) {
  while (*text && *used + 1 < size) buf[(*used)++] = *text++;
  buf[*used] = '\0';
}

size_t pcvcc_fault_words(int code, char *buf, size_t size) {
  size_t used = 0;
  int i, any = 0;
  if (size == 0) return 0;
  buf[0] = '\0';
  for (i = 0; i < PCVCC_N_FAULTS; ++i) {
    if (code & pcvcc_fault_names[i].bit) {
      if (any++) append(buf, size, &used, ", ");
      append(buf, size, &used, pcvcc_fault_names[i].words);
    }
  }
  if (!any) append(buf, size, &used, "healthy");
  return used;
}
