/* pcvcc_host.c: see pcvcc_host.h. */
#define _POSIX_C_SOURCE 200112L /* clock_gettime, clock_nanosleep */

#include "pcvcc_host.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

long long pcvcc_now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (long long)ts.tv_sec * PCVCC_NS_PER_S + ts.tv_nsec;
}

void pcvcc_sleep_until(long long t_ns) {
  struct timespec ts;
  ts.tv_sec = (time_t)(t_ns / PCVCC_NS_PER_S);
  ts.tv_nsec = (long)(t_ns % PCVCC_NS_PER_S);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

static int compare_ll(const void *a, const void *b) {
  const long long x = *(const long long *)a, y = *(const long long *)b;
  return (x > y) - (x < y);
}

/* The smallest sample with at least pct percent of the samples at or below it. */
static long long rank(const long long *sorted, long n, int pct) {
  const long k = (pct * n + 99) / 100;
  return sorted[(k < 1 ? 1 : k) - 1];
}

pcvcc_stats pcvcc_stats_of(long long *ns, long n) {
  pcvcc_stats s;
  double sum = 0.0;
  long i;
  memset(&s, 0, sizeof s);
  if (n <= 0) return s;
  for (i = 0; i < n; ++i) sum += (double)ns[i];
  qsort(ns, (size_t)n, sizeof *ns, compare_ll);
  s.n = n;
  s.min = ns[0];
  s.median = rank(ns, n, 50);
  s.p99 = rank(ns, n, 99);
  s.max = ns[n - 1];
  s.mean = sum / (double)n;
  return s;
}

void pcvcc_print_stats_json(FILE *fp, const char *name, pcvcc_stats s, const char *tail) {
  if (s.n == 0) {
    fprintf(fp, "  \"%s\": null%s\n", name, tail);
    return;
  }
  fprintf(fp, "  \"%s\": {\"n\": %ld, \"min\": %lld, \"median\": %lld, \"p99\": %lld, \"max\": %lld, \"mean\": %.1f}%s\n",
          name, s.n, s.min, s.median, s.p99, s.max, s.mean, tail);
}

int pcvcc_parse_long(const char *text, long lo, long hi, long *out) {
  char *end = NULL;
  long n;
  errno = 0;
  n = strtol(text, &end, 10);
  if (errno || end == text || *end != '\0' || n < lo || n > hi) return 0;
  *out = n;
  return 1;
}

long pcvcc_read_records(const char *path, double *rows, long max_records, int record, int stride) {
  FILE *fp = fopen(path, "rb");
  long k;
  if (!fp) {
    fprintf(stderr, "error: cannot open %s: %s\n", path, strerror(errno));
    return -1;
  }
  for (k = 0; k < max_records; ++k)
    if (fread(rows + k * stride, sizeof(double) * (size_t)record, 1, fp) != 1) break;
  if (ferror(fp) || k == 0 || fgetc(fp) != EOF) {
    fprintf(stderr, "error: %s: expected 1 to %ld records of %d doubles\n", path, max_records, record);
    fclose(fp);
    return -1;
  }
  fclose(fp);
  return k;
}

FILE *pcvcc_open_file(const char *path, char *tmp, size_t tmp_size) {
  if (strcmp(path, "-") == 0) return stdout;
  if ((size_t)snprintf(tmp, tmp_size, "%s.tmp", path) >= tmp_size) {
    errno = ENAMETOOLONG;
    return NULL;
  }
  return fopen(tmp, "w");
}

int pcvcc_finish_file(FILE *fp, const char *path, const char *tmp, int ok) {
  int written;
  if (!fp) {
    fprintf(stderr, "error: cannot open %s: %s\n", path, strerror(errno));
    return 1;
  }
  if (fp == stdout) return (fflush(fp) == 0 && !ferror(fp) && ok) ? 0 : 1;
  written = !ferror(fp);
  if (fclose(fp) != 0) written = 0;
  if (ok && written && rename(tmp, path) == 0) return 0;
  if (ok) fprintf(stderr, "error: cannot write %s: %s\n", path, strerror(errno));
  remove(tmp);
  return 1;
}
