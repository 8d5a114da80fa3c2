/* mcu_libm_trace.c: mcu_libm.h on the target, linked with -Wl,--wrap=sin,--wrap=cos,... : each
 * call goes to the real function (newlib's) and its argument and result are recorded. */
#include <stdint.h>
#include <string.h>

#include "mcu_board.h"
#include "mcu_libm.h"

#define BUFFER_RECORDS 512

static long trace_file = -1;
static uint64_t buffer[BUFFER_RECORDS][3]; /* records: id, argument bits, result bits */
static int used;


int mcu_libm_open(const char *path) {
  trace_file = mcu_open(path, "wb");
  used = 0;
  return trace_file < 0 ? -1 : 0;
}

void mcu_libm_flush(void) {
  if (trace_file >= 0 && used > 0) (void)mcu_write(trace_file, buffer, (size_t)used * sizeof buffer[0]);
  used = 0;
}

long mcu_libm_misses(void) { return 0; }

void mcu_libm_close(void) {
  mcu_libm_flush();
  if (trace_file >= 0) mcu_close(trace_file);
  trace_file = -1;
}

static void record(unsigned id, uint64_t x, uint64_t y) {
  if (used == BUFFER_RECORDS) mcu_libm_flush();
  buffer[used][0] = id;
  buffer[used][1] = x;
  buffer[used][2] = y;
  ++used;
}

static uint64_t bits64(double v) {
  uint64_t u;
  memcpy(&u, &v, sizeof u);
  return u;
}

static uint64_t bits32(float v) {
  uint32_t u;
  memcpy(&u, &v, sizeof u);
  return u;
}

#define TRACE64(name, id)                  \
  double __wrap_##name(double x) {         \
    double y = __real_##name(x);           \
    record(id, bits64(x), bits64(y));      \
    return y;                              \
  }
#define TRACE32(name, id)                  \
  float __wrap_##name(float x) {           \
    float y = __real_##name(x);            \
    record(id, bits32(x), bits32(y));      \
    return y;                              \
  }

TRACE64(sin, MCU_LIBM_SIN)
TRACE64(cos, MCU_LIBM_COS)
TRACE64(exp, MCU_LIBM_EXP)
TRACE64(expm1, MCU_LIBM_EXPM1)
TRACE32(sinf, MCU_LIBM_SINF)
TRACE32(cosf, MCU_LIBM_COSF)
TRACE32(expf, MCU_LIBM_EXPF)
TRACE32(expm1f, MCU_LIBM_EXPM1F)
