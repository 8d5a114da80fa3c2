/* mcu_libm_none.c: mcu_libm.h for the counting build: the maths library is called unwrapped. */
#include "mcu_libm.h"

int mcu_libm_open(const char *path) { return path ? 0 : -1; }

void mcu_libm_flush(void) {}

long mcu_libm_misses(void) { return 0; }

void mcu_libm_close(void) {}
