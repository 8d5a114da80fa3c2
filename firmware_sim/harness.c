/* Firmware-in-the-loop harness: one task of a generated model, closed loop, at its fixed period.
 *
 * Every period k = 0..N (t = k h) it measures r(q), evaluates the task's desired path, calls the
 * controller step and logs one row; between periods the plant holds omega over h. This is
 * run_python (pcvcc/sim/runner.py) statement for statement, so that the two logs compare entry
 * by entry. All the maths is generated: PCVCC_CONFIG_H names the model's config header, which
 * declares the functions and maps the model's names onto the PCVCC_* names used here. This file
 * only steps, times, paces and logs.
 *
 * Memory is fixed at compile time from the generated sizes: no heap.
 *
 * Build: see firmware_sim/Makefile (`pcvcc build`). Run with --help for the options.
 */
#define _POSIX_C_SOURCE 200112L /* clock_gettime, clock_nanosleep */

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef PCVCC_CONFIG_H
#error "define PCVCC_CONFIG_H as the generated config header, e.g. -DPCVCC_CONFIG_H='\"sim_config.h\"'"
#endif
#include PCVCC_CONFIG_H

/* The loop below wires the roles' ports together; a model whose ports do not fit stops here. */
#define PCVCC_STATIC_ASSERT(name, cond) typedef char pcvcc_assert_##name[(cond) ? 1 : -1]
PCVCC_STATIC_ASSERT(one_time_input, PCVCC_STEP_IN_T_SIZE == 1 && PCVCC_PATH_IN_T_SIZE == 1);
PCVCC_STATIC_ASSERT(q_everywhere, PCVCC_PLANT_IN_Q_SIZE == PCVCC_STEP_IN_Q_SIZE &&
                    PCVCC_PLANT_OUT_Q_NEXT_SIZE == PCVCC_STEP_IN_Q_SIZE &&
                    PCVCC_MEASURE_IN_Q_SIZE == PCVCC_STEP_IN_Q_SIZE);
PCVCC_STATIC_ASSERT(s_loops, PCVCC_STEP_OUT_S_NEXT_SIZE == PCVCC_STEP_IN_S_SIZE);
PCVCC_STATIC_ASSERT(omega_drives_plant, PCVCC_PLANT_IN_OMEGA_SIZE == PCVCC_STEP_OUT_OMEGA_SIZE);
PCVCC_STATIC_ASSERT(path_feeds_step, PCVCC_PATH_OUT_R_P_SIZE == PCVCC_STEP_IN_R_P_SIZE &&
                    PCVCC_PATH_OUT_DR_P_SIZE == PCVCC_STEP_IN_DR_P_SIZE &&
                    PCVCC_MEASURE_OUT_R_SIZE == PCVCC_PATH_OUT_R_P_SIZE);
PCVCC_STATIC_ASSERT(mount_point_xy, PCVCC_MEASURE_OUT_S_L_SIZE >= 2);
PCVCC_STATIC_ASSERT(log_row, 1 + PCVCC_STEP_IN_Q_SIZE + PCVCC_STEP_IN_S_SIZE + PCVCC_STEP_OUT_OMEGA_SIZE +
                    PCVCC_MEASURE_OUT_R_SIZE + PCVCC_PATH_OUT_R_P_SIZE + 1 + 2 +
                    PCVCC_STEP_OUT_ACTIVE_SIZE + PCVCC_STEP_OUT_FAULT_SIZE == PCVCC_LOG_N_COLUMNS);
PCVCC_STATIC_ASSERT(monitor_loops, PCVCC_STEP_IN_MON_SIZE == PCVCC_STEP_OUT_MON_NEXT_SIZE &&
                    PCVCC_STEP_IN_SEQ_SIZE == 1 && PCVCC_STEP_OUT_FAULT_SIZE == 1);

#define EXIT_USAGE 2
#define EXIT_FAULT 3
#define NS_PER_S 1000000000LL
#define PATH_MAX_LEN 4096

/* Settings: fixed for one run, from the command line. */
typedef struct {
  const pcvcc_task *task;
  int scheme;          /* index into pcvcc_scheme_names and the task's parameter vectors */
  long steps;          /* periods to run: rows k = 0..steps */
  int realtime;        /* pace every period on CLOCK_MONOTONIC */
  const char *out;     /* log CSV; "-" is stdout */
  const char *timing;  /* timing JSON, or NULL */
  long log_every;      /* write every n-th row (and the last): long soak runs */
  int stop_on_fault;   /* end the run at the first fault, exit EXIT_FAULT */
  long nan_k;          /* fault injection: period whose measurement gets a NaN, or -1 */
  int nan_input;       /* ... in this step input (PCVCC_STEP_IN_*) */
  int nan_index;       /* ... at this entry */
  long freeze_k;       /* fault injection: first period of a frozen sensor, or -1 */
  long freeze_n;       /* ... and how many periods it stays frozen */
} Settings;

/* Workspace: the loop's state, the inputs it gathers, and the generated functions' work memory. */
typedef struct {
  double t;                                   /* 1: time of the period [s] */
  double q[PCVCC_STEP_IN_Q_SIZE];             /* nq: configuration (the plant's, true) */
  double q_meas[PCVCC_STEP_IN_Q_SIZE];        /* nq: configuration as the sensor reports it */
  double seq;                                 /* 1: the measurement's sequence counter */
  double mon[PCVCC_STEP_IN_MON_SIZE];         /* 2: the step's monitor state (last seq, stale) */
  double s_in[PCVCC_STEP_IN_S_SIZE];          /* 6: s as passed to the step (fault injection) */
  double r_p_in[PCVCC_PATH_OUT_R_P_SIZE];     /* 6: r_p as passed to the step */
  double dr_p_in[PCVCC_PATH_OUT_DR_P_SIZE];   /* 6: r_p' as passed to the step */
  double s[PCVCC_STEP_IN_S_SIZE];             /* 6: auxiliary state of the step */
  double q_next[PCVCC_PLANT_OUT_Q_NEXT_SIZE]; /* nq: configuration one period later */
  double r[PCVCC_MEASURE_OUT_R_SIZE];         /* 6: measured end-effector points [m] */
  double s_l[PCVCC_MEASURE_OUT_S_L_SIZE];     /* 3: left mount point [m] */
  double r_p[PCVCC_PATH_OUT_R_P_SIZE];        /* 6: desired end-effector points [m] */
  double dr_p[PCVCC_PATH_OUT_DR_P_SIZE];      /* 6: their rates [m/s] */
  const casadi_real *arg[PCVCC_MAX_SZ_ARG];   /* max sz_arg: input pointers, NULL reads as zeros */
  casadi_real *res[PCVCC_MAX_SZ_RES];         /* max sz_res: output pointers, NULL is not written */
  casadi_int iw[PCVCC_MAX_SZ_IW];             /* max sz_iw */
  casadi_real w[PCVCC_MAX_SZ_W];              /* max sz_w */
} Workspace;

/* Outputs: the controller's outputs of the current period and the run's timing. */
typedef struct {
  double omega[PCVCC_STEP_OUT_OMEGA_SIZE];     /* n_omega: commanded velocities [rad/s] */
  double s_next[PCVCC_STEP_OUT_S_NEXT_SIZE];   /* 6: auxiliary state for the next period */
  double mon_next[PCVCC_STEP_OUT_MON_NEXT_SIZE]; /* 2: monitor state for the next period */
  double fault;                                /* 1: PCVCC_FAULT_* bits, 0 when healthy */
  double active[PCVCC_STEP_OUT_ACTIVE_SIZE];   /* n_omega: +1 / -1 on the upper / lower bound */
  double step_err[PCVCC_STEP_OUT_TRACK_ERR_SIZE]; /* 1: the step's own |r_p - r| (not logged) */
  double step_r[PCVCC_STEP_OUT_R_SIZE];        /* 6: the step's r (not logged) */
  double step_s_l[PCVCC_STEP_OUT_S_L_SIZE];    /* 3: the step's s_l (not logged) */
  double track_err;                            /* 1: |r_p - r| of the measurement [m] */
  long long call_ns[PCVCC_MAX_STEPS + 1];      /* calls: each controller call's duration [ns] */
  long calls;
  long missed;                                 /* periods whose work ended after their deadline */
  long fault_periods;                          /* periods with a non-zero fault code */
  long fault_events;                           /* changes of the fault code */
} Outputs;

static Settings settings;
static Workspace work;
static Outputs outputs;

static void usage(FILE *fp, const char *prog) {
  fprintf(fp,
          "usage: %s --task NAME [--scheme pcvcc|min-norm] [--out FILE] [--timing FILE]\n"
          "       %*s [--steps N] [--realtime] [--log-every N] [--stop-on-fault]\n"
          "       %*s [--inject-nan T:INPUT:I] [--freeze T:N]\n"
          "       %s --list | --help\n"
          "Runs a task of model '%s' closed loop at %g Hz and writes its log as CSV.\n"
          "  --task NAME      the task (see --list)\n"
          "  --scheme S       pcvcc (default) or min-norm\n"
          "  --out FILE       the log CSV (default: - for stdout), written atomically\n"
          "  --timing FILE    controller call times and missed deadlines as JSON\n"
          "  --steps N        run only the first N periods (default: the task's duration)\n"
          "  --realtime       pace each period on the monotonic clock and count missed deadlines\n"
          "  --log-every N    write every N-th row of the log (and the last; default 1)\n"
          "  --stop-on-fault  end the run at the first fault (exit 3), the log written up to it\n"
          "  --inject-nan T:INPUT:I  the step's INPUT (q, s, r_p or dr_p) gets a NaN at entry I\n"
          "                   for the one period at time T [s]\n"
          "  --freeze T:N     the sensor freezes for N periods from time T [s]: same q, same seq\n"
          "  --list           list the tasks and exit\n"
          "Exit status: 0 on success, 2 on bad arguments, 3 when --stop-on-fault ended the run,\n"
          "1 on any other error.\n",
          prog, (int)strlen(prog), "", (int)strlen(prog), "", prog, PCVCC_MODEL_NAME, PCVCC_RATE_HZ);
}

static int usage_error(const char *prog, const char *what, const char *value) {
  fprintf(stderr, "%s: error: %s%s%s\n", prog, what, value ? ": " : "", value ? value : "");
  usage(stderr, prog);
  return EXIT_USAGE;
}

static const pcvcc_task *find_task(const char *name) {
  int i;
  for (i = 0; i < PCVCC_N_TASKS; ++i)
    if (strcmp(pcvcc_tasks[i].name, name) == 0) return &pcvcc_tasks[i];
  return NULL;
}

static int find_scheme(const char *name) {
  int i;
  for (i = 0; i < PCVCC_N_SCHEMES; ++i)
    if (strcmp(pcvcc_scheme_names[i], name) == 0) return i;
  return -1;
}

static void list_tasks(void) {
  int i;
  for (i = 0; i < PCVCC_N_TASKS; ++i)
    printf("%-14s %-9s %g s, %ld periods\n", pcvcc_tasks[i].name, pcvcc_solver_names[pcvcc_tasks[i].solver],
           pcvcc_tasks[i].duration, pcvcc_tasks[i].steps);
}

static long period_of(double t) { return lround(t / PCVCC_PERIOD); }

/* "T:INPUT:I" -> period, input index, entry. Returns 0 when it does not parse or fit. */
static int parse_nan(const char *text, Settings *st) {
  static const struct { const char *name; int input, size; } inputs[] = {
      {"q", PCVCC_STEP_IN_Q, PCVCC_STEP_IN_Q_SIZE}, {"s", PCVCC_STEP_IN_S, PCVCC_STEP_IN_S_SIZE},
      {"r_p", PCVCC_STEP_IN_R_P, PCVCC_STEP_IN_R_P_SIZE}, {"dr_p", PCVCC_STEP_IN_DR_P, PCVCC_STEP_IN_DR_P_SIZE}};
  char name[16];
  double t;
  int index, used = 0;
  size_t i;
  if (sscanf(text, "%lf:%15[a-z_]:%d%n", &t, name, &index, &used) != 3 || text[used] != '\0' || t < 0)
    return 0;
  for (i = 0; i < sizeof inputs / sizeof inputs[0]; ++i) {
    if (strcmp(name, inputs[i].name) == 0 && index >= 0 && index < inputs[i].size) {
      st->nan_k = period_of(t);
      st->nan_input = inputs[i].input;
      st->nan_index = index;
      return 1;
    }
  }
  return 0;
}

/* "T:N" -> first period and length of a frozen sensor. Returns 0 when it does not parse. */
static int parse_freeze(const char *text, Settings *st) {
  double t;
  long n;
  int used = 0;
  if (sscanf(text, "%lf:%ld%n", &t, &n, &used) != 2 || text[used] != '\0' || t < 0 || n < 1) return 0;
  st->freeze_k = period_of(t);
  st->freeze_n = n;
  return 1;
}

static int parse_count(const char *text, long lo, long hi, long *out) {
  char *end = NULL;
  long n;
  errno = 0;
  n = strtol(text, &end, 10);
  if (errno || end == text || *end != '\0' || n < lo || n > hi) return 0;
  *out = n;
  return 1;
}

/* Parses argv into st. Returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, Settings *st) {
  const char *prog = argv[0];
  const char *steps_text = NULL;
  int i;
  st->task = NULL;
  st->scheme = 0;
  st->steps = -1;
  st->realtime = 0;
  st->out = "-";
  st->timing = NULL;
  st->log_every = 1;
  st->stop_on_fault = 0;
  st->nan_k = -1;
  st->nan_input = -1;
  st->nan_index = -1;
  st->freeze_k = -1;
  st->freeze_n = 0;
  for (i = 1; i < argc; ++i) {
    const char *a = argv[i];
    const int has_value = i + 1 < argc;
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      usage(stdout, prog);
      return 0;
    } else if (strcmp(a, "--list") == 0) {
      list_tasks();
      return 0;
    } else if (strcmp(a, "--realtime") == 0) {
      st->realtime = 1;
    } else if (strcmp(a, "--stop-on-fault") == 0) {
      st->stop_on_fault = 1;
    } else if (strcmp(a, "--log-every") == 0 || strcmp(a, "--inject-nan") == 0 || strcmp(a, "--freeze") == 0) {
      const char *v;
      if (!has_value) return usage_error(prog, "missing value after", a);
      v = argv[++i];
      if (strcmp(a, "--log-every") == 0) {
        if (!parse_count(v, 1, 1000000000L, &st->log_every))
          return usage_error(prog, "--log-every needs a whole number >= 1", v);
      } else if (strcmp(a, "--inject-nan") == 0) {
        if (!parse_nan(v, st))
          return usage_error(prog, "--inject-nan needs T:INPUT:I, INPUT one of q, s, r_p, dr_p, I an entry", v);
      } else if (!parse_freeze(v, st)) {
        return usage_error(prog, "--freeze needs T:N, a time [s] and a number of periods >= 1", v);
      }
    } else if (strcmp(a, "--task") == 0 || strcmp(a, "--scheme") == 0 || strcmp(a, "--out") == 0 ||
               strcmp(a, "--timing") == 0 || strcmp(a, "--steps") == 0) {
      const char *v;
      if (!has_value) return usage_error(prog, "missing value after", a);
      v = argv[++i];
      if (strcmp(a, "--task") == 0) {
        st->task = find_task(v);
        if (!st->task) return usage_error(prog, "unknown task (see --list)", v);
      } else if (strcmp(a, "--scheme") == 0) {
        st->scheme = find_scheme(v);
        if (st->scheme < 0) return usage_error(prog, "unknown scheme", v);
      } else if (strcmp(a, "--out") == 0) {
        st->out = v;
      } else if (strcmp(a, "--timing") == 0) {
        st->timing = v;
      } else {
        steps_text = v;
      }
    } else {
      return usage_error(prog, "unknown argument", a);
    }
  }
  if (!st->task) return usage_error(prog, "--task is required", NULL);
  st->steps = st->task->steps;
  if (steps_text) {
    long n;
    if (!parse_count(steps_text, 0, st->task->steps, &n)) {
      fprintf(stderr, "%s: error: --steps needs a whole number from 0 to %ld (the task's periods), got '%s'\n",
              prog, st->task->steps, steps_text);
      usage(stderr, prog);
      return EXIT_USAGE;
    }
    st->steps = n;
  }
  return -1;
}

static long long now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (long long)ts.tv_sec * NS_PER_S + ts.tv_nsec;
}

static void sleep_until(long long t_ns) {
  struct timespec ts;
  ts.tv_sec = (time_t)(t_ns / NS_PER_S);
  ts.tv_nsec = (long)(t_ns % NS_PER_S);
  /* Absolute time: a signal only shortens the wait, and a late period does not shift the rest. */
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

static void clear_ports(Workspace *ws) {
  int i;
  for (i = 0; i < PCVCC_MAX_SZ_ARG; ++i) ws->arg[i] = NULL;
  for (i = 0; i < PCVCC_MAX_SZ_RES; ++i) ws->res[i] = NULL;
}

static int measure(Workspace *ws) {
  clear_ports(ws);
  ws->arg[PCVCC_MEASURE_IN_Q] = ws->q;
  ws->res[PCVCC_MEASURE_OUT_R] = ws->r;
  ws->res[PCVCC_MEASURE_OUT_S_L] = ws->s_l;
  return pcvcc_measure(ws->arg, ws->res, ws->iw, ws->w, 0);
}

static int desired_path(const Settings *st, Workspace *ws) {
  clear_ports(ws);
  ws->arg[PCVCC_PATH_IN_T] = &ws->t;
  ws->res[PCVCC_PATH_OUT_R_P] = ws->r_p;
  ws->res[PCVCC_PATH_OUT_DR_P] = ws->dr_p;
  return st->task->path(ws->arg, ws->res, ws->iw, ws->w, 0);
}

/* What the sensor delivers in period k: fresh (q, seq) unless frozen, and the injected NaN. */
static void sense(const Settings *st, Workspace *ws, long k) {
  const int frozen = st->freeze_k >= 0 && k >= st->freeze_k && k < st->freeze_k + st->freeze_n;
  if (!frozen) {
    memcpy(ws->q_meas, ws->q, sizeof ws->q_meas);
    ws->seq = (double)(k + 1); /* the monitor starts at zeros: the first fresh seq is 1 */
  }
  memcpy(ws->s_in, ws->s, sizeof ws->s_in);
  memcpy(ws->r_p_in, ws->r_p, sizeof ws->r_p_in);
  memcpy(ws->dr_p_in, ws->dr_p, sizeof ws->dr_p_in);
  if (k == st->nan_k) {
    double *target = st->nan_input == PCVCC_STEP_IN_Q ? ws->q_meas
                     : st->nan_input == PCVCC_STEP_IN_S ? ws->s_in
                     : st->nan_input == PCVCC_STEP_IN_R_P ? ws->r_p_in : ws->dr_p_in;
    target[st->nan_index] = NAN;
  }
}

/* The controller call, timed on its own: nothing else runs between the two clock reads. */
static int control(const Settings *st, Workspace *ws, Outputs *out) {
  const pcvcc_function step = pcvcc_step_functions[st->task->solver];
  long long t0, t1;
  int rc;
  clear_ports(ws);
  ws->arg[PCVCC_STEP_IN_T] = &ws->t;
  ws->arg[PCVCC_STEP_IN_Q] = ws->q_meas;
  ws->arg[PCVCC_STEP_IN_S] = ws->s_in;
  ws->arg[PCVCC_STEP_IN_R_P] = ws->r_p_in;
  ws->arg[PCVCC_STEP_IN_DR_P] = ws->dr_p_in;
  ws->arg[PCVCC_STEP_IN_P] = st->task->p[st->scheme];
  ws->arg[PCVCC_STEP_IN_SEQ] = &ws->seq;
  ws->arg[PCVCC_STEP_IN_MON] = ws->mon;
  ws->res[PCVCC_STEP_OUT_OMEGA] = out->omega;
  ws->res[PCVCC_STEP_OUT_S_NEXT] = out->s_next;
  ws->res[PCVCC_STEP_OUT_MON_NEXT] = out->mon_next;
  ws->res[PCVCC_STEP_OUT_FAULT] = &out->fault;
  ws->res[PCVCC_STEP_OUT_ACTIVE] = out->active;
  ws->res[PCVCC_STEP_OUT_TRACK_ERR] = out->step_err;
  ws->res[PCVCC_STEP_OUT_R] = out->step_r;
  ws->res[PCVCC_STEP_OUT_S_L] = out->step_s_l;
  t0 = now_ns();
  rc = step(ws->arg, ws->res, ws->iw, ws->w, 0);
  t1 = now_ns();
  out->call_ns[out->calls++] = t1 - t0;
  return rc;
}

static int advance_plant(Workspace *ws, const Outputs *out) {
  int rc;
  clear_ports(ws);
  ws->arg[PCVCC_PLANT_IN_Q] = ws->q;
  ws->arg[PCVCC_PLANT_IN_OMEGA] = out->omega;
  ws->res[PCVCC_PLANT_OUT_Q_NEXT] = ws->q_next;
  rc = pcvcc_plant(ws->arg, ws->res, ws->iw, ws->w, 0);
  memcpy(ws->q, ws->q_next, sizeof ws->q);
  memcpy(ws->s, out->s_next, sizeof ws->s);
  memcpy(ws->mon, out->mon_next, sizeof ws->mon);
  return rc;
}

static double distance(const double *a, const double *b, int n) {
  double sum = 0.0;
  int i;
  for (i = 0; i < n; ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return sqrt(sum);
}

static void put(FILE *fp, const double *v, int n) {
  int i;
  for (i = 0; i < n; ++i) fprintf(fp, ",%.17g", v[i]);
}

/* One log row, in log_columns(m) order: t, q, s, omega, r, r_p, |r_p - r|, x_sl, y_sl, active, fault. */
static void log_row(FILE *fp, const Workspace *ws, const Outputs *out) {
  fprintf(fp, "%.17g", ws->t);
  put(fp, ws->q, PCVCC_STEP_IN_Q_SIZE);
  put(fp, ws->s, PCVCC_STEP_IN_S_SIZE);
  put(fp, out->omega, PCVCC_STEP_OUT_OMEGA_SIZE);
  put(fp, ws->r, PCVCC_MEASURE_OUT_R_SIZE);
  put(fp, ws->r_p, PCVCC_PATH_OUT_R_P_SIZE);
  put(fp, &out->track_err, 1);
  put(fp, ws->s_l, 2);
  put(fp, out->active, PCVCC_STEP_OUT_ACTIVE_SIZE);
  put(fp, &out->fault, 1);
  fputc('\n', fp);
}

static int compare_ll(const void *a, const void *b) {
  const long long x = *(const long long *)a, y = *(const long long *)b;
  return (x > y) - (x < y);
}

typedef struct {
  long long min, median, p99, max; /* [ns] */
} Stats;

/* Nearest-rank statistics; sorts the samples in place. */
static Stats call_stats(long long *ns, long n) {
  Stats s = {0, 0, 0, 0};
  if (n == 0) return s;
  qsort(ns, (size_t)n, sizeof *ns, compare_ll);
  s.min = ns[0];
  s.median = ns[(n + 1) / 2 - 1];
  s.p99 = ns[(99 * n + 99) / 100 - 1];
  s.max = ns[n - 1];
  return s;
}

/* Opens `path` for an atomic write: the data goes to `tmp` (path + ".tmp") and finish_file renames. */
static FILE *open_file(const char *path, char *tmp, size_t size) {
  if (strcmp(path, "-") == 0) return stdout;
  if ((size_t)snprintf(tmp, size, "%s.tmp", path) >= size) {
    fprintf(stderr, "error: path too long: %s\n", path);
    return NULL;
  }
  return fopen(tmp, "w");
}

static int finish_file(FILE *fp, const char *path, const char *tmp, int ok) {
  int written;
  if (fp == stdout) return (fflush(fp) == 0 && !ferror(fp) && ok) ? 0 : 1;
  written = !ferror(fp);
  if (fclose(fp) != 0) written = 0;
  if (ok && written && rename(tmp, path) == 0) return 0;
  if (ok) fprintf(stderr, "error: cannot write %s: %s\n", path, strerror(errno));
  remove(tmp); /* a failed run leaves no half-written file behind */
  return 1;
}

static int write_timing(const Settings *st, const Outputs *out, Stats s) {
  char tmp[PATH_MAX_LEN];
  FILE *fp = open_file(st->timing, tmp, sizeof tmp);
  if (!fp) {
    fprintf(stderr, "error: cannot open %s: %s\n", st->timing, strerror(errno));
    return 1;
  }
  fprintf(fp,
          "{\n  \"model\": \"%s\",\n  \"task\": \"%s\",\n  \"scheme\": \"%s\",\n  \"period_s\": %.17g,\n"
          "  \"steps\": %ld,\n  \"calls\": %ld,\n  \"realtime\": %s,\n  \"missed_deadlines\": %ld,\n"
          "  \"fault_periods\": %ld,\n  \"fault_events\": %ld,\n"
          "  \"step_ns\": {\"min\": %lld, \"median\": %lld, \"p99\": %lld, \"max\": %lld}\n}\n",
          PCVCC_MODEL_NAME, st->task->name, pcvcc_scheme_names[st->scheme], PCVCC_PERIOD, st->steps,
          out->calls, st->realtime ? "true" : "false", out->missed, out->fault_periods, out->fault_events,
          s.min, s.median, s.p99, s.max);
  return finish_file(fp, st->timing, tmp, 1);
}

/* Every change of the fault code goes to stderr with its time: onsets and recoveries. */
static void report_fault(Outputs *out, double t, long k, int code, int previous) {
  static const struct { int bit; const char *name; } names[] = {
      {PCVCC_FAULT_INPUT, "non-finite input"}, {PCVCC_FAULT_SINGULAR, "K near singular"},
      {PCVCC_FAULT_STALE, "stale sensor"}, {PCVCC_FAULT_PARAM, "bad parameters"},
      {PCVCC_FAULT_OVERFLOW, "overflow"}};
  size_t i;
  int any = 0;
  out->fault_events++;
  fprintf(stderr, "%s: t = %.6f s (k = %ld): fault code %d (was %d)", PCVCC_MODEL_NAME, t, k, code, previous);
  for (i = 0; i < sizeof names / sizeof names[0]; ++i)
    if (code & names[i].bit) fprintf(stderr, "%s%s", any++ ? ", " : ": ", names[i].name);
  fprintf(stderr, "%s\n", code == 0 ? ": cleared" : (code & PCVCC_FAULT_STOPPING ? "; robot stopped" : ""));
}

/* The closed loop; run_python's loop in C. Returns 0, EXIT_FAULT when --stop-on-fault ended it,
   or 1 after reporting a failure. */
static int run(const Settings *st, Workspace *ws, Outputs *out, FILE *log) {
  const long long start = now_ns();
  int last_fault = 0;
  long k;
  memcpy(ws->q, st->task->q0, sizeof ws->q);
  memset(ws->s, 0, sizeof ws->s);
  memset(ws->mon, 0, sizeof ws->mon);
  ws->seq = 0.0;
  out->calls = 0;
  out->missed = 0;
  out->fault_periods = 0;
  out->fault_events = 0;
  fprintf(log, "%s\n", PCVCC_LOG_HEADER);
  for (k = 0; k <= st->steps; ++k) {
    int code;
    ws->t = (double)k * PCVCC_PERIOD;
    if (measure(ws) || desired_path(st, ws)) {
      fprintf(stderr, "error: a generated function failed at k = %ld (t = %g s)\n", k, ws->t);
      return 1;
    }
    sense(st, ws, k);
    if (control(st, ws, out)) {
      fprintf(stderr, "error: the controller step failed at k = %ld (t = %g s)\n", k, ws->t);
      return 1;
    }
    out->track_err = distance(ws->r_p, ws->r, PCVCC_PATH_OUT_R_P_SIZE);
    code = (int)out->fault;
    if (code) out->fault_periods++;
    if (code != last_fault) report_fault(out, ws->t, k, code, last_fault);
    if (k % st->log_every == 0 || k == st->steps || (code && st->stop_on_fault)) log_row(log, ws, out);
    if (code && st->stop_on_fault) {
      fprintf(stderr, "%s: --stop-on-fault: stopped at t = %.6f s with fault code %d; the log up to it is written\n",
              PCVCC_MODEL_NAME, ws->t, code);
      return EXIT_FAULT;
    }
    last_fault = code;
    if (k < st->steps) {
      if (advance_plant(ws, out)) {
        fprintf(stderr, "error: the plant step failed at k = %ld\n", k);
        return 1;
      }
      if (st->realtime) {
        /* From the start time, not the previous deadline: periods that are not whole
           nanoseconds do not drift. */
        const long long deadline = start + llround((double)(k + 1) * PCVCC_PERIOD * (double)NS_PER_S);
        if (now_ns() > deadline) out->missed++;
        sleep_until(deadline);
      }
    }
  }
  return 0;
}

int main(int argc, char **argv) {
  char tmp[PATH_MAX_LEN];
  FILE *log;
  Stats s;
  int rc = parse_args(argc, argv, &settings);
  if (rc >= 0) return rc;
  log = open_file(settings.out, tmp, sizeof tmp);
  if (!log) {
    fprintf(stderr, "%s: error: cannot open %s: %s\n", argv[0], settings.out, strerror(errno));
    return 1;
  }
  rc = run(&settings, &work, &outputs, log);
  /* a fault stop still keeps the log: it is complete up to the faulty period */
  if (finish_file(log, settings.out, tmp, rc == 0 || rc == EXIT_FAULT) != 0) return 1;
  if (rc != 0) return rc;
  s = call_stats(outputs.call_ns, outputs.calls);
  fprintf(stderr,
          "%s: %s (%s), %ld controller calls: min %.3f us, median %.3f us, p99 %.3f us, max %.3f us; "
          "%s\n",
          PCVCC_MODEL_NAME, settings.task->name, pcvcc_scheme_names[settings.scheme], outputs.calls,
          1e-3 * (double)s.min, 1e-3 * (double)s.median, 1e-3 * (double)s.p99, 1e-3 * (double)s.max,
          settings.realtime ? (outputs.missed ? "DEADLINES MISSED (see --timing)" : "no missed deadlines")
                            : "not paced");
  if (settings.realtime && outputs.missed)
    fprintf(stderr, "%s: %ld of %ld periods missed their deadline\n", PCVCC_MODEL_NAME, outputs.missed,
            settings.steps);
  return settings.timing ? write_timing(&settings, &outputs, s) : 0;
}
