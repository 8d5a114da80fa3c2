/* mcu_board_host.c: mcu_board.h on the host, so that an MCU program runs there too: its
 * command line from argv, files through stdio, no clock and no stack measurement. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mcu_board.h"

#define MAX_FILES 8

static int host_argc;
static char **host_argv;
static FILE *files[MAX_FILES];

int main(int argc, char **argv) {
  host_argc = argc;
  host_argv = argv;
  return mcu_main();
}

int mcu_args(char *buf, size_t size) {
  size_t used = 0;
  int i;
  if (size == 0) return -1;
  buf[0] = '\0';
  for (i = 0; i < host_argc; ++i) {
    size_t n = strlen(host_argv[i]);
    if (used + n + 2 > size) return -1;
    if (used) buf[used++] = ' ';
    memcpy(buf + used, host_argv[i], n + 1);
    used += n;
  }
  return 0;
}

long mcu_open(const char *path, const char *mode) {
  long i;
  for (i = 0; i < MAX_FILES; ++i) {
    if (!files[i]) {
      files[i] = fopen(path, mode);
      return files[i] ? i : -1;
    }
  }
  return -1;
}

int mcu_read(long handle, void *buf, size_t n) {
  return handle >= 0 && handle < MAX_FILES && files[handle] && fread(buf, 1, n, files[handle]) == n ? 0 : -1;
}

int mcu_write(long handle, const void *buf, size_t n) {
  return handle >= 0 && handle < MAX_FILES && files[handle] && fwrite(buf, 1, n, files[handle]) == n ? 0 : -1;
}

void mcu_close(long handle) {
  if (handle >= 0 && handle < MAX_FILES && files[handle]) {
    fclose(files[handle]);
    files[handle] = NULL;
  }
}

void mcu_print(const char *text) { fputs(text, stdout); }

void mcu_exit(int status) { exit(status); }

unsigned long mcu_ticks(void) { return 0; }

unsigned long mcu_ticks_between(unsigned long start, unsigned long end) { return end - start; }

void mcu_paint_stack(void) {}

size_t mcu_stack_used(void) { return 0; }
