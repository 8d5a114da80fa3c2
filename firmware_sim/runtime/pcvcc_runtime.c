/* pcvcc_runtime.c: see pcvcc_runtime.h. */
#include "pcvcc_runtime.h"

#include <string.h>

/* The wiring below fits the generated check's ports; a model whose ports do not fit stops here. */
PCVCC_STATIC_ASSERT(check_params_ports, PCVCC_CHECK_PARAMS_IN_P_SIZE == PCVCC_NP &&
                    PCVCC_CHECK_PARAMS_OUT_BAD_SIZE == PCVCC_NP);
PCVCC_STATIC_ASSERT(check_memory_ports, PCVCC_CHECK_MEMORY_IN_MEM_SIZE == PCVCC_MEM_SIZE &&
                    PCVCC_CHECK_MEMORY_OUT_BAD_MEM_SIZE == PCVCC_MEM_SIZE &&
                    PCVCC_CHECK_MEMORY_OUT_BAD_S_SIZE == PCVCC_CHECK_MEMORY_IN_S_SIZE);

void pcvcc_clear_ports(pcvcc_work *work) {
  int i;
  for (i = 0; i < PCVCC_MAX_SZ_ARG; ++i) work->arg[i] = NULL;
  for (i = 0; i < PCVCC_MAX_SZ_RES; ++i) work->res[i] = NULL;
}

void pcvcc_memory_reset(pcvcc_memory *mem) { memset(mem, 0, sizeof *mem); }

void pcvcc_step_in_defaults(pcvcc_step_in *in) {
  memset(in, 0, sizeof *in);
  in->age = -1;
  in->hold = 1;
}

/* The count of non-zero flags in flags[0..n), the first in *first. */
static int count_flags(const casadi_real *flags, int n, int offset, int *first) {
  int i, count = 0;
  for (i = 0; i < n; ++i) {
    if (flags[i] != 0) {
      if (count == 0 && first) *first = offset + i;
      ++count;
    }
  }
  return count;
}

int pcvcc_params_refused(const casadi_real *p, int *first, pcvcc_work *work) {
  casadi_real bad[PCVCC_NP];
  pcvcc_clear_ports(work);
  work->arg[PCVCC_CHECK_PARAMS_IN_P] = p;
  work->res[PCVCC_CHECK_PARAMS_OUT_BAD] = bad;
  if (pcvcc_check_params(work->arg, work->res, work->iw, work->w, 0)) return -1;
  return count_flags(bad, PCVCC_NP, 0, first);
}

int pcvcc_memory_refused(const pcvcc_memory *mem, int *first, pcvcc_work *work) {
  casadi_real bad_s[PCVCC_CHECK_MEMORY_IN_S_SIZE], bad_mem[PCVCC_MEM_SIZE];
  int n;
  pcvcc_clear_ports(work);
  work->arg[PCVCC_CHECK_MEMORY_IN_S] = mem->s;
  work->arg[PCVCC_CHECK_MEMORY_IN_MEM] = mem->mem;
  work->res[PCVCC_CHECK_MEMORY_OUT_BAD_S] = bad_s;
  work->res[PCVCC_CHECK_MEMORY_OUT_BAD_MEM] = bad_mem;
  if (pcvcc_check_memory(work->arg, work->res, work->iw, work->w, 0)) return -1;
  n = count_flags(bad_s, PCVCC_CHECK_MEMORY_IN_S_SIZE, 0, first);
  if (n) return n + count_flags(bad_mem, PCVCC_MEM_SIZE, PCVCC_CHECK_MEMORY_IN_S_SIZE, NULL);
  return count_flags(bad_mem, PCVCC_MEM_SIZE, PCVCC_CHECK_MEMORY_IN_S_SIZE, first);
}

/* Appends text to buf at *used, keeping the terminator; stops when buf is full. */
static void append(char *buf, size_t size, size_t *used, const char *text) {
  while (*text && *used + 1 < size) buf[(*used)++] = *text++;
  buf[*used] = '\0';
}

/* A small whole number in decimal (entries are counted from 1). */
static void append_count(char *buf, size_t size, size_t *used, int n) {
  char digits[12];
  int k = 0;
  do {
    digits[k++] = (char)('0' + n % 10);
    n /= 10;
  } while (n > 0 && k < 11);
  while (k > 0) {
    char one[2];
    one[0] = digits[--k];
    one[1] = '\0';
    append(buf, size, used, one);
  }
}

/* The build's value of entry `index` of p when a fixed-geometry build folded it, else NULL. */
static const char *fixed_value(int index) {
#ifdef PCVCC_FIXED_GEOMETRY
  int i;
  for (i = 0; i < PCVCC_N_FIXED_ENTRIES; ++i)
    if (pcvcc_fixed_entries[i].index == index) return pcvcc_fixed_entries[i].value;
#else
  (void)index;
#endif
  return NULL;
}

size_t pcvcc_param_words(int index, char *buf, size_t size) {
  size_t used = 0;
  int i;
  if (size == 0) return 0;
  buf[0] = '\0';
  for (i = 0; i < PCVCC_N_PARAM_FIELDS; ++i) {
    const pcvcc_field *f = &pcvcc_param_fields[i];
    if (index >= f->offset && index < f->offset + f->size) {
      const char *fixed = fixed_value(index);
      append(buf, size, &used, f->name);
      if (f->size > 1) {
        append(buf, size, &used, "[");
        append_count(buf, size, &used, index - f->offset + 1);
        append(buf, size, &used, "]");
      }
      if (f->unit[0]) {
        append(buf, size, &used, " [");
        append(buf, size, &used, f->unit);
        append(buf, size, &used, "]");
      }
      /* a folded entry is refused only for differing from the build's value (which is in range) */
      append(buf, size, &used, fixed ? ": differs from the fixed-geometry build's " : ": allowed ");
      append(buf, size, &used, fixed ? fixed : f->range);
      return used;
    }
  }
  append(buf, size, &used, "(no such parameter)");
  return used;
}

int pcvcc_step(pcvcc_function step, const pcvcc_step_in *in, const casadi_real *p, const pcvcc_memory *mem,
               pcvcc_memory *next, pcvcc_step_out *out, pcvcc_work *work) {
  pcvcc_clear_ports(work);
  pcvcc_step_ports(in, p, mem, next, out, work->arg, work->res);
  return step(work->arg, work->res, work->iw, work->w, 0);
}

void pcvcc_controller_init(pcvcc_controller *c, int solver) {
  memset(c, 0, sizeof *c);
  c->step = pcvcc_step_functions[solver >= 0 && solver < PCVCC_N_SOLVERS ? solver : 0];
}

int pcvcc_controller_set_params(pcvcc_controller *c, const casadi_real *p) {
  int first = 0;
  const int refused = pcvcc_params_refused(p, &first, &c->work);
  if (refused < 0) return -1;
  if (refused > 0) return 1 + first;
  memcpy(c->p, p, sizeof c->p);
  c->ready = 1;
  return 0;
}

int pcvcc_controller_step(pcvcc_controller *c, const pcvcc_step_in *in, pcvcc_step_out *out) {
  int rc;
  if (!c->ready) {
    memset(out, 0, sizeof *out);
    out->fault = PCVCC_FAULT_PARAM;
    return 0;
  }
  rc = pcvcc_step(c->step, in, c->p, &c->mem[c->now], &c->mem[1 - c->now], out, &c->work);
  if (rc == 0) c->now = 1 - c->now;
  return rc;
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
