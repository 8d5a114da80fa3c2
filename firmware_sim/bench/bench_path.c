/* Instruction-count program for one task's desired path (pcvcc bench).
 *
 * Evaluates the path r_p(t), r_p'(t), r_p''(t) of the task named by --task at --calls times
 * spread evenly over the task's duration (t_k = k T / calls, k = 0 .. calls-1: every segment of
 * a recorded path is visited, in order, as in a run), and prints one JSON object: the task, its
 * path function's name, the calls and a checksum of what they returned (so that the compiler
 * keeps every call). Callgrind, run by pcvcc bench with --toggle-collect on the path function,
 * counts the instructions per evaluation; the program itself times nothing.
 *
 * The generated model comes in through the simulation's tables (pcvcc_tasks.h).
 *
 * Build: firmware_sim/Makefile, target bench-path.
 */
#include <stdio.h>
#include <string.h>

#include "pcvcc_host.h"
#include "pcvcc_tasks.h"

#define MAX_CALLS 10000000L

static void usage(FILE *fp, const char *prog) {
  fprintf(fp,
          "usage: %s --task NAME [--calls N]\n"
          "Evaluates the desired path of model '%s''s task NAME at N times over its duration\n"
          "(default 1000, at most %ld) and prints JSON.\n"
          "Exit status: 0 on success, 2 on bad arguments, 1 when the path function fails.\n",
          prog, PCVCC_MODEL_NAME, MAX_CALLS);
}

/* Returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, const char **task, long *calls) {
  int i;
  for (i = 1; i < argc; ++i) {
    const char *a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      usage(stdout, argv[0]);
      return 0;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, "%s: error: unknown argument or missing value: %s\n", argv[0], a);
      usage(stderr, argv[0]);
      return PCVCC_EXIT_USAGE;
    }
    if (strcmp(a, "--task") == 0) {
      *task = argv[++i];
    } else if (strcmp(a, "--calls") == 0) {
      if (!pcvcc_parse_long(argv[++i], 1, MAX_CALLS, calls)) {
        fprintf(stderr, "%s: error: --calls needs a whole number from 1 to %ld, got '%s'\n", argv[0], MAX_CALLS,
                argv[i]);
        return PCVCC_EXIT_USAGE;
      }
    } else {
      fprintf(stderr, "%s: error: unknown argument: %s\n", argv[0], a);
      usage(stderr, argv[0]);
      return PCVCC_EXIT_USAGE;
    }
  }
  if (!*task) {
    fprintf(stderr, "%s: error: --task is required\n", argv[0]);
    usage(stderr, argv[0]);
    return PCVCC_EXIT_USAGE;
  }
  return -1;
}

/* The path's work memory: static, like the other bench programs' (sized from the headers). */
static pcvcc_sim_work work;

int main(int argc, char **argv) {
  const char *name = NULL;
  const pcvcc_task *task;
  long calls = 1000, k;
  double checksum = 0.0;
  int rc = parse_args(argc, argv, &name, &calls), i;
  if (rc >= 0) return rc;
  task = pcvcc_find_task(name);
  if (!task) {
    fprintf(stderr, "%s: error: model '%s' has no task '%s'\n", argv[0], PCVCC_MODEL_NAME, name);
    return PCVCC_EXIT_USAGE;
  }
  for (k = 0; k < calls; ++k) {
    double r_p[6], dr_p[6], ddr_p[6];
    const double t = task->duration * (double)k / (double)calls;
    if (pcvcc_path_at(task->path, t, r_p, dr_p, ddr_p, &work)) {
      fprintf(stderr, "%s: error: the path of task '%s' failed at t = %g s\n", argv[0], name, t);
      return 1;
    }
    for (i = 0; i < 6; ++i) checksum += r_p[i] + dr_p[i] + ddr_p[i];
  }
  printf("{\n  \"model\": \"%s\",\n  \"task\": \"%s\",\n  \"path_function\": \"%s\",\n  \"calls\": %ld,\n"
         "  \"checksum\": %.17g\n}\n",
         PCVCC_MODEL_NAME, name, task->path_name, calls, checksum);
  return fflush(stdout) == 0 ? 0 : 1;
}
