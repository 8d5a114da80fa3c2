/* Timing program for one generated controller step (pcvcc bench).
 *
 * Reads a file of states, each the step's inputs laid end to end in input-index order as raw
 * native-endian doubles, and calls the tracking step on them in turn, cycling, --calls times
 * after --warmup untimed calls. The caller states the size of every input and output
 * (--inputs, --outputs, comma-separated, in index order); they are checked against the header
 * for the ports the header names, so that the program needs no change when the step gains one. Each call
 * is timed on its own with CLOCK_MONOTONIC, as the harness times it; the cost of the two clock
 * reads is measured separately and reported, not subtracted. Prints one JSON object on stdout.
 * With --omega FILE it also writes the step's omega at each state once (raw doubles), so that
 * the caller can check the compiled answers against CasADi's.
 *
 * The generated model comes in through the runtime (pcvcc_runtime.h); the clock, statistics and
 * record reading are the host tools' (pcvcc_host.h), shared with bench_qp.c and the harness.
 * Memory is static, sized from the generated headers.
 *
 * Build: firmware_sim/Makefile, target bench (`pcvcc bench` builds and runs it).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pcvcc_host.h"
#include "pcvcc_runtime.h"

#define MAX_STATES 20001L  /* states in the file, at most (ok-straight at 1 kHz has 10001) */
#define MAX_CALLS 2000000L
/* doubles of all inputs together, and of all outputs: the generated ports' sizes, so that a
 * parameter or memory field added to the step needs no edit here */
#define MAX_RECORD (PCVCC_STEP_IN_T_SIZE + PCVCC_STEP_IN_Q_SIZE + PCVCC_STEP_IN_AGE_SIZE + \
                    PCVCC_STEP_IN_SEQ_SIZE + PCVCC_STEP_IN_R_P_SIZE + PCVCC_STEP_IN_DR_P_SIZE + \
                    PCVCC_STEP_IN_DDR_P_SIZE + PCVCC_STEP_IN_P_SIZE + PCVCC_STEP_IN_HOLD_SIZE + \
                    PCVCC_STEP_IN_S_SIZE + PCVCC_STEP_IN_MEM_SIZE)
#define MAX_OUT (PCVCC_STEP_OUT_OMEGA_SIZE + PCVCC_STEP_OUT_S_NEXT_SIZE + PCVCC_STEP_OUT_MEM_NEXT_SIZE + \
                 PCVCC_STEP_OUT_FAULT_SIZE + PCVCC_STEP_OUT_TRACK_ERR_SIZE + PCVCC_STEP_OUT_ACTIVE_SIZE + \
                 PCVCC_STEP_OUT_R_SIZE + PCVCC_STEP_OUT_S_L_SIZE)

/* Settings: from the command line. */
typedef struct {
  const char *states; /* state file */
  int in_size[PCVCC_STEP_N_IN];   /* n_in: doubles of each input */
  int out_size[PCVCC_STEP_N_OUT]; /* n_out: doubles of each output */
  const char *omega;  /* omega output file, or NULL */
  long calls;         /* timed calls */
  long warmup;        /* untimed calls before them */
} Settings;

/* Workspace: the states, the ports and the step's work memory. */
typedef struct {
  double states[MAX_STATES][MAX_RECORD];       /* states x record: the step's inputs, laid end to end */
  long n_states;
  int record;                                  /* doubles per state */
  int offset[PCVCC_STEP_N_IN];                 /* n_in: where each input starts in a record */
  int out_offset[PCVCC_STEP_N_OUT];            /* n_out: where each output starts in Outputs.out */
  pcvcc_work work;                             /* the step's ports and work memory */
} Workspace;

/* Outputs: the step's outputs of the latest call and every timed call's duration. */
typedef struct {
  double out[MAX_OUT];                             /* all outputs, laid end to end */
  long long call_ns[MAX_CALLS];                    /* calls: each call's duration [ns] */
  long long clock_ns[MAX_CALLS];                   /* calls: two back-to-back clock reads [ns] */
  double checksum;                                 /* sum of omega over the timed calls */
} Outputs;

static void usage(FILE *fp, const char *prog) {
  fprintf(fp,
          "usage: %s --states FILE --inputs N,N,... --outputs N,N,... [--calls N] [--warmup N]\n"
          "       %*s [--omega FILE]\n"
          "Times model '%s''s tracking step per call on the states in FILE (each its %d inputs'\n"
          "doubles, laid end to end) and prints JSON.\n"
          "  --inputs, --outputs   the size of each input and output, in index order\n"
          "  --calls N      timed calls, cycling over the states (default 100000, at most %ld)\n"
          "  --warmup N     untimed calls first (default 1000)\n"
          "  --omega FILE   write omega at each state, once, as raw doubles\n"
          "Exit status: 0 on success, 2 on bad arguments, 1 on any other error.\n",
          prog, (int)strlen(prog), "", PCVCC_MODEL_NAME, PCVCC_STEP_N_IN, MAX_CALLS);
}

/* Parses "N,N,..." into exactly n sizes. */
static int parse_sizes(const char *text, int *size, int n) {
  int i = 0;
  const char *at = text;
  while (*at && i < n) {
    char *end = NULL;
    long v = strtol(at, &end, 10);
    if (end == at || v < 0 || v > MAX_RECORD) return -1;
    size[i++] = (int)v;
    at = end;
    if (*at == ',') ++at;
    else if (*at != '\0') return -1;
  }
  return (i == n && *at == '\0') ? 0 : -1;
}

/* The ports the header names must have the header's sizes. */
static int check_layout(const Settings *st) {
  const int ok = st->in_size[PCVCC_STEP_IN_T] == PCVCC_STEP_IN_T_SIZE &&
                 st->in_size[PCVCC_STEP_IN_Q] == PCVCC_STEP_IN_Q_SIZE &&
                 st->in_size[PCVCC_STEP_IN_S] == PCVCC_STEP_IN_S_SIZE &&
                 st->in_size[PCVCC_STEP_IN_R_P] == PCVCC_STEP_IN_R_P_SIZE &&
                 st->in_size[PCVCC_STEP_IN_DR_P] == PCVCC_STEP_IN_DR_P_SIZE &&
                 st->in_size[PCVCC_STEP_IN_P] == PCVCC_STEP_IN_P_SIZE &&
                 st->out_size[PCVCC_STEP_OUT_OMEGA] == PCVCC_STEP_OUT_OMEGA_SIZE;
  int i, in = 0, out = 0;
  for (i = 0; i < PCVCC_STEP_N_IN; ++i) in += st->in_size[i];
  for (i = 0; i < PCVCC_STEP_N_OUT; ++i) out += st->out_size[i];
  if (!ok || in > MAX_RECORD || out > MAX_OUT) {
    fprintf(stderr, "error: --inputs/--outputs do not match model '%s''s step (%d input and %d output doubles)\n",
            PCVCC_MODEL_NAME, MAX_RECORD, MAX_OUT);
    return 1;
  }
  return 0;
}

/* Returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, Settings *st) {
  int i;
  const char *inputs = NULL, *outputs = NULL;
  st->states = NULL;
  st->omega = NULL;
  st->calls = 100000;
  st->warmup = 1000;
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
    if (strcmp(a, "--states") == 0) {
      st->states = argv[++i];
    } else if (strcmp(a, "--omega") == 0) {
      st->omega = argv[++i];
    } else if (strcmp(a, "--inputs") == 0) {
      inputs = argv[++i];
    } else if (strcmp(a, "--outputs") == 0) {
      outputs = argv[++i];
    } else if (strcmp(a, "--calls") == 0 || strcmp(a, "--warmup") == 0) {
      long *dst = strcmp(a, "--calls") == 0 ? &st->calls : &st->warmup;
      if (!pcvcc_parse_long(argv[++i], 0, MAX_CALLS, dst)) {
        fprintf(stderr, "%s: error: %s needs a whole number from 0 to %ld, got '%s'\n", argv[0], a, MAX_CALLS,
                argv[i]);
        return PCVCC_EXIT_USAGE;
      }
    } else {
      fprintf(stderr, "%s: error: unknown argument: %s\n", argv[0], a);
      usage(stderr, argv[0]);
      return PCVCC_EXIT_USAGE;
    }
  }
  if (!st->states || !inputs || !outputs) {
    fprintf(stderr, "%s: error: --states, --inputs and --outputs are required\n", argv[0]);
    usage(stderr, argv[0]);
    return PCVCC_EXIT_USAGE;
  }
  if (parse_sizes(inputs, st->in_size, PCVCC_STEP_N_IN) || parse_sizes(outputs, st->out_size, PCVCC_STEP_N_OUT)) {
    fprintf(stderr, "%s: error: --inputs needs %d sizes and --outputs %d, comma-separated\n", argv[0],
            PCVCC_STEP_N_IN, PCVCC_STEP_N_OUT);
    return PCVCC_EXIT_USAGE;
  }
  if (check_layout(st)) return PCVCC_EXIT_USAGE;
  return -1;
}

static void set_offsets(const Settings *st, Workspace *ws) {
  int i, at = 0;
  for (i = 0; i < PCVCC_STEP_N_IN; ++i) {
    ws->offset[i] = at;
    at += st->in_size[i];
  }
  ws->record = at;
  for (i = 0, at = 0; i < PCVCC_STEP_N_OUT; ++i) {
    ws->out_offset[i] = at;
    at += st->out_size[i];
  }
}

/* Every input at state k's record, every output into Outputs.out. */
static void point_at(Workspace *ws, Outputs *out, long k) {
  int i;
  pcvcc_clear_ports(&ws->work);
  for (i = 0; i < PCVCC_STEP_N_IN; ++i) ws->work.arg[i] = ws->states[k] + ws->offset[i];
  for (i = 0; i < PCVCC_STEP_N_OUT; ++i) ws->work.res[i] = out->out + ws->out_offset[i];
}

/* The tracking step (Eq. 27). */
static pcvcc_function tracking_step(void) { return pcvcc_step_functions[PCVCC_SOLVER_TRACKING]; }

/* The step's omega at each state, once, to `path` (written whole). */
static int write_omega(const char *path, pcvcc_function step, Workspace *ws, Outputs *out) {
  char tmp[4096];
  FILE *fp = pcvcc_open_file(path, tmp, sizeof tmp);
  long k;
  int ok = fp != NULL;
  for (k = 0; ok && k < ws->n_states; ++k) {
    point_at(ws, out, k);
    ok = step(ws->work.arg, ws->work.res, ws->work.iw, ws->work.w, 0) == 0 &&
         fwrite(out->out + ws->out_offset[PCVCC_STEP_OUT_OMEGA], sizeof(double) * PCVCC_STEP_OUT_OMEGA_SIZE, 1,
                fp) == 1;
  }
  return pcvcc_finish_file(fp, path, tmp, ok);
}

/* The states, the step's memory and the timings: static, the arrays are too large for a stack. */
static Settings settings;
static Workspace work;
static Outputs outputs;

int main(int argc, char **argv) {
  const pcvcc_function step = tracking_step();
  long k, i;
  int rc = parse_args(argc, argv, &settings);
  if (rc >= 0) return rc;
  if (!step) {
    fprintf(stderr, "error: model '%s' has no tracking step\n", PCVCC_MODEL_NAME);
    return 1;
  }
  set_offsets(&settings, &work);
  work.n_states = pcvcc_read_records(settings.states, &work.states[0][0], MAX_STATES, work.record, MAX_RECORD);
  if (work.n_states < 0) return 1;
  for (k = 0; k < settings.warmup; ++k) {
    point_at(&work, &outputs, k % work.n_states);
    if (step(work.work.arg, work.work.res, work.work.iw, work.work.w, 0)) {
      fprintf(stderr, "error: the step failed on state %ld\n", k % work.n_states);
      return 1;
    }
  }
  outputs.checksum = 0.0;
  for (k = 0; k < settings.calls; ++k) {
    long long t0, t1;
    point_at(&work, &outputs, k % work.n_states);
    t0 = pcvcc_now_ns();
    rc = step(work.work.arg, work.work.res, work.work.iw, work.work.w, 0);
    t1 = pcvcc_now_ns();
    if (rc) {
      fprintf(stderr, "error: the step failed on state %ld\n", k % work.n_states);
      return 1;
    }
    outputs.call_ns[k] = t1 - t0;
    for (i = 0; i < PCVCC_STEP_OUT_OMEGA_SIZE; ++i)
      outputs.checksum += outputs.out[work.out_offset[PCVCC_STEP_OUT_OMEGA] + i];
  }
  for (k = 0; k < settings.calls; ++k) {
    const long long t0 = pcvcc_now_ns();
    outputs.clock_ns[k] = pcvcc_now_ns() - t0;
  }
  if (settings.omega && write_omega(settings.omega, step, &work, &outputs)) return 1;
  printf("{\n  \"model\": \"%s\",\n  \"solver\": \"tracking\",\n  \"record_doubles\": %d,\n"
         "  \"states\": %ld,\n  \"warmup\": %ld,\n  \"checksum\": %.17g,\n",
         PCVCC_MODEL_NAME, work.record, work.n_states, settings.warmup, outputs.checksum);
  pcvcc_print_stats_json(stdout, "clock_ns", pcvcc_stats_of(outputs.clock_ns, settings.calls), ",");
  pcvcc_print_stats_json(stdout, "step_ns", pcvcc_stats_of(outputs.call_ns, settings.calls), "");
  printf("}\n");
  return fflush(stdout) == 0 ? 0 : 1;
}
