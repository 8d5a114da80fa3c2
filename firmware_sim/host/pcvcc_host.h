/* pcvcc_host.h: what the hand-written host programs (harness, benchmark programs) share and a
 * microcontroller does not need: the monotonic clock, per-call statistics, argument parsing,
 * records of raw doubles, and files written whole or not at all. Model-independent: it includes
 * no generated header. POSIX (clock_gettime, clock_nanosleep). */
#ifndef PCVCC_HOST_H
#define PCVCC_HOST_H

#include <stdio.h>

#define PCVCC_EXIT_USAGE 2
#define PCVCC_NS_PER_S 1000000000LL

/* Nearest-rank statistics of per-call times [ns], as pcvcc.bench.timing computes them. */
typedef struct {
  long n;
  long long min, median, p99, max; /* [ns] */
  double mean;                     /* [ns] */
} pcvcc_stats;

/* CLOCK_MONOTONIC [ns]. */
long long pcvcc_now_ns(void);

/* Sleeps until the monotonic time t_ns [ns] (absolute: a signal only shortens the wait, and a
 * late period does not shift the rest). */
void pcvcc_sleep_until(long long t_ns);

/* The statistics of n samples; sorts them in place. All zero for n = 0. */
pcvcc_stats pcvcc_stats_of(long long *ns, long n);

/* `"name": {"n": .., "min": .., "median": .., "p99": .., "max": .., "mean": ..}` and `tail`, or
 * `"name": null` when there are no samples. */
void pcvcc_print_stats_json(FILE *fp, const char *name, pcvcc_stats s, const char *tail);

/* A whole number from lo to hi. Returns 1 and sets *out when `text` is one, else 0. */
int pcvcc_parse_long(const char *text, long lo, long hi, long *out);

/* Reads records of `record` doubles (raw, native-endian) from `path` into rows of `stride`
 * doubles of `rows`, at most max_records of them; the file must hold a whole number of records,
 * at least one. Returns the number read, or -1 after printing why on stderr. */
long pcvcc_read_records(const char *path, double *rows, long max_records, int record, int stride);

/* Opens `path` for an atomic write: the data goes to `tmp` (path + ".tmp", tmp_size bytes for
 * the name) and pcvcc_finish_file renames it. "-" is stdout. NULL (errno set) on failure. */
FILE *pcvcc_open_file(const char *path, char *tmp, size_t tmp_size);

/* Closes a file of pcvcc_open_file: renamed onto `path` when `ok` and written whole, removed
 * otherwise (a failed run leaves no half-written file). Returns 0 when the file stands; a NULL
 * fp (the open failed) is reported on stderr and returns 1. */
int pcvcc_finish_file(FILE *fp, const char *path, const char *tmp, int ok);

#endif /* PCVCC_HOST_H */
