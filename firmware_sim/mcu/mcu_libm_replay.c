/* mcu_libm_replay.c: mcu_libm.h on the host, linked with -Wl,--wrap=sin,... : each call returns
 * the target's result for the same argument, from the record mcu_libm_trace.c wrote. GCC may
 * merge sin and cos of one argument into sincos on the host, so sincos is answered from the
 * same record. A host program; it may use the C library. */
#define _GNU_SOURCE /* sincos, sincosf */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mcu_libm.h"

typedef struct {
  uint64_t id, x, y;
} entry;

static entry *table;
static size_t n_table;
static long misses;

void __wrap_sincos(double x, double *s, double *c);
void __wrap_sincosf(float x, float *s, float *c);

static int by_key(const void *a, const void *b) {
  const entry *p = a, *q = b;
  if (p->id != q->id) return p->id < q->id ? -1 : 1;
  return p->x < q->x ? -1 : p->x > q->x;
}

int mcu_libm_open(const char *path) {
  FILE *fp = fopen(path, "rb");
  long size;
  if (!fp) return -1;
  if (fseek(fp, 0, SEEK_END) != 0 || (size = ftell(fp)) < 0 || fseek(fp, 0, SEEK_SET) != 0) {
    fclose(fp);
    return -1;
  }
  n_table = (size_t)size / sizeof(entry);
  table = malloc(n_table ? n_table * sizeof(entry) : 1);
  if (!table || fread(table, sizeof(entry), n_table, fp) != n_table) {
    fclose(fp);
    return -1;
  }
  fclose(fp);
  qsort(table, n_table, sizeof(entry), by_key);
  return 0;
}

void mcu_libm_flush(void) {}

long mcu_libm_misses(void) { return misses; }

void mcu_libm_close(void) {
  free(table);
  table = NULL;
  n_table = 0;
}

/* The target's result for (id, x), or 0 with a miss counted. */
static int lookup(unsigned id, uint64_t x, uint64_t *y) {
  entry key;
  const entry *hit;
  key.id = id;
  key.x = x;
  key.y = 0;
  hit = n_table ? bsearch(&key, table, n_table, sizeof(entry), by_key) : NULL;
  if (!hit) {
    ++misses;
    return 0;
  }
  *y = hit->y;
  return 1;
}

static double replay64(unsigned id, double x, double (*own)(double)) {
  uint64_t u, r;
  double y;
  memcpy(&u, &x, sizeof u);
  if (!lookup(id, u, &r)) return own(x);
  memcpy(&y, &r, sizeof y);
  return y;
}

static float replay32(unsigned id, float x, float (*own)(float)) {
  uint32_t u, r32;
  uint64_t r;
  float y;
  memcpy(&u, &x, sizeof u);
  if (!lookup(id, u, &r)) return own(x);
  r32 = (uint32_t)r;
  memcpy(&y, &r32, sizeof y);
  return y;
}

double __wrap_sin(double x) { return replay64(MCU_LIBM_SIN, x, __real_sin); }
double __wrap_cos(double x) { return replay64(MCU_LIBM_COS, x, __real_cos); }
double __wrap_exp(double x) { return replay64(MCU_LIBM_EXP, x, __real_exp); }
double __wrap_expm1(double x) { return replay64(MCU_LIBM_EXPM1, x, __real_expm1); }
float __wrap_sinf(float x) { return replay32(MCU_LIBM_SINF, x, __real_sinf); }
float __wrap_cosf(float x) { return replay32(MCU_LIBM_COSF, x, __real_cosf); }
float __wrap_expf(float x) { return replay32(MCU_LIBM_EXPF, x, __real_expf); }
float __wrap_expm1f(float x) { return replay32(MCU_LIBM_EXPM1F, x, __real_expm1f); }

void __wrap_sincos(double x, double *s, double *c) {
  *s = __wrap_sin(x);
  *c = __wrap_cos(x);
}

void __wrap_sincosf(float x, float *s, float *c) {
  *s = __wrap_sinf(x);
  *c = __wrap_cosf(x);
}
