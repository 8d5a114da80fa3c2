/* Timing program for CasADi's qrqp code-generated for Eq. 12 (pcvcc bench).
 *
 * bench_qrqp.c/.h are written by `pcvcc bench` (casadi.conic(..., "qrqp").generate) for the QP's
 * sparsity: H = I, A = K's structural pattern. This reads a file of QPs, each the nonzeros of the
 * solver's inputs h, g, a, lba, uba, lbx, ubx laid end to end (sizes from the generated
 * sparsity) as raw native-endian doubles, solves them in turn, cycling, --calls times after
 * --warmup untimed solves, each timed on its own with CLOCK_MONOTONIC. Cold (x0, lam_x0, lam_a0
 * zero) unless --warm, which starts each solve from the previous one's x and multipliers.
 * Prints one JSON object on stdout; --x FILE writes each QP's solution once (raw doubles).
 *
 * The clock, statistics and record reading are the host tools' (pcvcc_host.h), shared with
 * bench_step.c and the harness.
 *
 * Build: firmware_sim/Makefile, target bench-qp.
 */
#include <stdio.h>
#include <string.h>

#include "bench_qrqp.h"
#include "pcvcc_host.h"

#define MAX_QPS 10001L
#define MAX_CALLS 2000000L
#define MAX_RECORD 256
#define MAX_N 256
#define N_DATA 7

static const char *const data_names[N_DATA] = {"h", "g", "a", "lba", "uba", "lbx", "ubx"};

/* Settings: from the command line. */
typedef struct {
  const char *qps;  /* QP file */
  const char *x;    /* solution output file, or NULL */
  long calls;       /* timed solves */
  long warmup;      /* untimed solves before them */
  int warm;         /* start each solve from the previous solution */
} Settings;

/* Workspace: the QPs, the ports and the solver's work memory. */
typedef struct {
  double qps[MAX_QPS][MAX_RECORD];   /* qps x record (record <= MAX_RECORD doubles used) */
  long n_qps;
  int record;                        /* doubles per QP */
  int index[N_DATA];                 /* input index of h, g, a, lba, uba, lbx, ubx */
  int offset[N_DATA];                /* where each starts in a record */
  int in_x0, in_lam_x0, in_lam_a0;   /* input indices of the warm start */
  int out_x, out_lam_x, out_lam_a;   /* output indices */
  int n, na;                         /* variables, constraints */
  const casadi_real *arg[bench_qrqp_SZ_ARG];
  casadi_real *res[bench_qrqp_SZ_RES];
  casadi_int iw[bench_qrqp_SZ_IW + 1];
  casadi_real w[bench_qrqp_SZ_W + 1];
} Workspace;

/* Outputs: the latest solution and multipliers, and every timed solve's duration. */
typedef struct {
  double x[MAX_N];          /* n */
  double lam_x[MAX_N];      /* n */
  double lam_a[MAX_N];      /* na */
  double cost;              /* 1 */
  long long call_ns[MAX_CALLS];
  long failed;              /* solves that returned nonzero */
} Outputs;

static void usage(FILE *fp, const char *prog) {
  fprintf(fp,
          "usage: %s --qps FILE [--calls N] [--warmup N] [--warm] [--x FILE]\n"
          "Times CasADi's generated qrqp per solve on the QPs in FILE and prints JSON.\n"
          "  --calls N    timed solves, cycling over the QPs (default 10000, at most %ld)\n"
          "  --warmup N   untimed solves first (default 100)\n"
          "  --warm       start each solve from the previous solution (default: cold)\n"
          "  --x FILE     write each QP's solution once, as raw doubles\n",
          prog, MAX_CALLS);
}

/* Nonzeros of a generated sparsity: nrow, ncol, then colind and rows; colind[0] is always 0, so
 * a 1 there marks CasADi's compact form of a dense pattern. */
static int nnz(const casadi_int *sp) { return sp[2] == 1 ? (int)(sp[0] * sp[1]) : (int)sp[2 + sp[1]]; }

static int find_in(const char *name) {
  int i;
  for (i = 0; i < (int)bench_qrqp_n_in(); ++i)
    if (strcmp(bench_qrqp_name_in(i), name) == 0) return i;
  return -1;
}

static int find_out(const char *name) {
  int i;
  for (i = 0; i < (int)bench_qrqp_n_out(); ++i)
    if (strcmp(bench_qrqp_name_out(i), name) == 0) return i;
  return -1;
}

/* The layout of a record, from the generated function's names and sparsities. */
static int layout(Workspace *ws) {
  int i, at = 0;
  for (i = 0; i < N_DATA; ++i) {
    ws->index[i] = find_in(data_names[i]);
    if (ws->index[i] < 0) {
      fprintf(stderr, "error: the generated QP has no input '%s'\n", data_names[i]);
      return 1;
    }
    ws->offset[i] = at;
    at += nnz(bench_qrqp_sparsity_in(ws->index[i]));
  }
  ws->record = at;
  ws->in_x0 = find_in("x0");
  ws->in_lam_x0 = find_in("lam_x0");
  ws->in_lam_a0 = find_in("lam_a0");
  ws->out_x = find_out("x");
  ws->out_lam_x = find_out("lam_x");
  ws->out_lam_a = find_out("lam_a");
  ws->n = nnz(bench_qrqp_sparsity_in(ws->index[1]));
  ws->na = nnz(bench_qrqp_sparsity_in(ws->index[3]));
  if (ws->record > MAX_RECORD || ws->n > MAX_N || ws->na > MAX_N || ws->in_x0 < 0 || ws->in_lam_x0 < 0 ||
      ws->in_lam_a0 < 0 || ws->out_x < 0 || ws->out_lam_x < 0 || ws->out_lam_a < 0) {
    fprintf(stderr, "error: the generated QP does not fit this program (record %d doubles)\n", ws->record);
    return 1;
  }
  return 0;
}

static void point_at(Workspace *ws, Outputs *out, long k, int warm) {
  int i;
  for (i = 0; i < bench_qrqp_SZ_ARG; ++i) ws->arg[i] = NULL;
  for (i = 0; i < bench_qrqp_SZ_RES; ++i) ws->res[i] = NULL;
  for (i = 0; i < N_DATA; ++i) ws->arg[ws->index[i]] = ws->qps[k] + ws->offset[i];
  if (warm) {
    ws->arg[ws->in_x0] = out->x;
    ws->arg[ws->in_lam_x0] = out->lam_x;
    ws->arg[ws->in_lam_a0] = out->lam_a;
  }
  ws->res[ws->out_x] = out->x;
  ws->res[ws->out_lam_x] = out->lam_x;
  ws->res[ws->out_lam_a] = out->lam_a;
  ws->res[find_out("cost")] = &out->cost;
}

static int parse_args(int argc, char **argv, Settings *st) {
  int i;
  st->qps = NULL;
  st->x = NULL;
  st->calls = 10000;
  st->warmup = 100;
  st->warm = 0;
  for (i = 1; i < argc; ++i) {
    const char *a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      usage(stdout, argv[0]);
      return 0;
    } else if (strcmp(a, "--warm") == 0) {
      st->warm = 1;
    } else if (i + 1 < argc && strcmp(a, "--qps") == 0) {
      st->qps = argv[++i];
    } else if (i + 1 < argc && strcmp(a, "--x") == 0) {
      st->x = argv[++i];
    } else if (i + 1 < argc && (strcmp(a, "--calls") == 0 || strcmp(a, "--warmup") == 0)) {
      if (!pcvcc_parse_long(argv[++i], 0, MAX_CALLS, strcmp(a, "--calls") == 0 ? &st->calls : &st->warmup)) {
        fprintf(stderr, "%s: error: %s needs a whole number from 0 to %ld\n", argv[0], a, MAX_CALLS);
        return PCVCC_EXIT_USAGE;
      }
    } else {
      fprintf(stderr, "%s: error: unknown argument or missing value: %s\n", argv[0], a);
      usage(stderr, argv[0]);
      return PCVCC_EXIT_USAGE;
    }
  }
  if (!st->qps) {
    fprintf(stderr, "%s: error: --qps is required\n", argv[0]);
    return PCVCC_EXIT_USAGE;
  }
  return -1;
}

/* Each QP's solution once, in order (warm: each from the previous one), to `path` (written whole). */
static int write_x(const char *path, Workspace *ws, Outputs *out, int warm) {
  char tmp[4096];
  FILE *fp = pcvcc_open_file(path, tmp, sizeof tmp);
  long k;
  int ok = fp != NULL;
  memset(out->x, 0, sizeof out->x);
  memset(out->lam_x, 0, sizeof out->lam_x);
  memset(out->lam_a, 0, sizeof out->lam_a);
  for (k = 0; ok && k < ws->n_qps; ++k) {
    point_at(ws, out, k, warm && k > 0);
    bench_qrqp(ws->arg, ws->res, ws->iw, ws->w, 0);
    ok = fwrite(out->x, sizeof(double) * (size_t)ws->n, 1, fp) == 1;
  }
  return pcvcc_finish_file(fp, path, tmp, ok);
}

/* The QPs, the solver's memory and the timings: static, the arrays are too large for a stack. */
static Settings settings;
static Workspace work;
static Outputs outputs;

int main(int argc, char **argv) {
  long k;
  int rc = parse_args(argc, argv, &settings);
  if (rc >= 0) return rc;
  if (layout(&work)) return 1;
  work.n_qps = pcvcc_read_records(settings.qps, &work.qps[0][0], MAX_QPS, work.record, MAX_RECORD);
  if (work.n_qps < 0) return 1;
  if (settings.x && write_x(settings.x, &work, &outputs, settings.warm)) return 1;
  for (k = 0; k < settings.warmup; ++k) {
    point_at(&work, &outputs, k % work.n_qps, settings.warm);
    bench_qrqp(work.arg, work.res, work.iw, work.w, 0);
  }
  outputs.failed = 0;
  for (k = 0; k < settings.calls; ++k) {
    long long t0, t1;
    point_at(&work, &outputs, k % work.n_qps, settings.warm);
    t0 = pcvcc_now_ns();
    rc = bench_qrqp(work.arg, work.res, work.iw, work.w, 0);
    t1 = pcvcc_now_ns();
    outputs.call_ns[k] = t1 - t0;
    if (rc) outputs.failed++;
  }
  printf("{\n  \"qps\": %ld,\n  \"record_doubles\": %d,\n  \"n\": %d,\n  \"na\": %d,\n  \"warm\": %s,\n"
         "  \"warmup\": %ld,\n  \"failed\": %ld,\n",
         work.n_qps, work.record, work.n, work.na, settings.warm ? "true" : "false", settings.warmup,
         outputs.failed);
  pcvcc_print_stats_json(stdout, "qp_ns", pcvcc_stats_of(outputs.call_ns, settings.calls), "");
  printf("}\n");
  return fflush(stdout) == 0 ? 0 : 1;
}
