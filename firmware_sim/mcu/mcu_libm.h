/* mcu_libm.h: a record of the maths library's results, so that the host can compute with the
 * target's sin, cos, exp and expm1 (and their float twins) and compare outputs bit for bit.
 *
 * The same program object is linked three ways (pcvcc/codegen/cross.py):
 *   mcu_libm_none.c   on the target for counting: these calls do nothing;
 *   mcu_libm_trace.c  on the target with -Wl,--wrap=sin,...: every call's argument and result
 *                     is appended to a file;
 *   mcu_libm_replay.c on the host with the same --wrap: each call looks its argument up in that
 *                     file and returns the target's result (a miss is counted and computed by
 *                     the host's own libm, so the comparison then shows where it differed).
 * The functions traced are the transcendental ones, whose last bit newlib and glibc may round
 * differently; +, -, *, / and sqrt are correctly rounded on both (IEEE 754), and the generated
 * code uses nothing else (cross.py checks the objects' undefined symbols). */
#ifndef MCU_LIBM_H
#define MCU_LIBM_H

/* Function ids in the file: one record is three little-endian uint64 (id, argument bits,
 * result bits; a float's bits in the low 32). */
#define MCU_LIBM_SIN 1
#define MCU_LIBM_COS 2
#define MCU_LIBM_EXP 3
#define MCU_LIBM_EXPM1 4
#define MCU_LIBM_SINF 5
#define MCU_LIBM_COSF 6
#define MCU_LIBM_EXPF 7
#define MCU_LIBM_EXPM1F 8

/* Opens the record (trace: for writing; replay: read whole). Returns 0, or -1. */
int mcu_libm_open(const char *path);

/* Writes what was recorded so far (trace); nothing otherwise. */
void mcu_libm_flush(void);

/* Calls whose argument was not in the record (replay), 0 otherwise. */
long mcu_libm_misses(void);

void mcu_libm_close(void);

/* The traced functions as the linker's --wrap names them (trace and replay define the __wrap_
 * ones; __real_ is the library's own). */
double __real_sin(double x);
double __real_cos(double x);
double __real_exp(double x);
double __real_expm1(double x);
float __real_sinf(float x);
float __real_cosf(float x);
float __real_expf(float x);
float __real_expm1f(float x);
double __wrap_sin(double x);
double __wrap_cos(double x);
double __wrap_exp(double x);
double __wrap_expm1(double x);
float __wrap_sinf(float x);
float __wrap_cosf(float x);
float __wrap_expf(float x);
float __wrap_expm1f(float x);

#endif /* MCU_LIBM_H */
