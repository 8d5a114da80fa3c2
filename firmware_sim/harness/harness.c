/* Firmware-in-the-loop harness: one task of a generated model, closed loop, at its fixed period.
 *
 * Every period k = 0..N (t = k h, or the sum of a jittery plant's true periods) it reads the
 * world (the plant of --plant: its sensors and delay line), evaluates the task's desired path,
 * calls the controller step and logs one row of the true state; between periods the world's
 * servos hold omega over h (a jittery plant's true period). This is
 * run_python (pcvcc/backends/python.py) statement for statement, so that the two logs compare entry
 * by entry. All the maths is generated; the wiring of the generated functions is the runtime's
 * (pcvcc_runtime.h, pcvcc_world.h), which includes the model's generated pcvcc_model.h. This
 * file only steps, times, paces and logs.
 *
 * Memory is fixed at compile time from the generated sizes: no heap.
 *
 * Build: see firmware_sim/Makefile (`pcvcc build`). Run with --help for the options.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pcvcc_host.h"
#include "pcvcc_world.h"

#define EXIT_FAULT 3
#define PATH_MAX_LEN 4096

/* Settings: fixed for one run, from the command line. */
typedef struct {
  const pcvcc_task *task;
  int scheme;          /* index into pcvcc_scheme_names and the task's parameter vectors */
  const pcvcc_plant_spec *plant; /* the world the task runs in (default: the first, ideal) */
  long steps;          /* periods to run: rows k = 0..steps */
  int realtime;        /* pace every period on CLOCK_MONOTONIC */
  const char *out;     /* log CSV; "-" is stdout */
  int binary;          /* the log as raw doubles instead of CSV */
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
  pcvcc_world world;                          /* the plant: the true state, servos, sensors */
  double p[PCVCC_NP];                         /* np: the task's parameters, told the plant's settings */
  double q_meas[PCVCC_NQ];                    /* nq: configuration as the sensor reports it */
  double seq;                                 /* 1: the measurement's sequence counter */
  double age;                                 /* 1: its age [periods] as the plant tells it (-1: unknown) */
  pcvcc_memory mem;                           /* the controller's memory (s, mem) */
  pcvcc_memory mem_in;                        /* ... as passed to the step (fault injection) */
  pcvcc_step_in in;                           /* the step's inputs this period */
  double r[PCVCC_MEASURE_OUT_R_SIZE];         /* 6: measured end-effector points [m] */
  double s_l[PCVCC_MEASURE_OUT_S_L_SIZE];     /* 3: left mount point [m] */
  double r_p[6];                              /* 6: desired end-effector points [m] */
  double dr_p[6];                             /* 6: their rates [m/s] */
  double ddr_p[6];                            /* 6: their second derivatives [m/s^2] */
  double row[PCVCC_LOG_N_COLUMNS];            /* the log row */
  pcvcc_work work;                            /* the step's ports and work memory */
  pcvcc_sim_work sim;                         /* the simulation functions' ports and work memory */
} Workspace;

/* Outputs: the controller's outputs of the current period and the run's timing. */
typedef struct {
  pcvcc_step_out step;                         /* the step's outputs */
  pcvcc_memory mem_next;                       /* the memory the next period starts from */
  long long call_ns[PCVCC_MAX_STEPS + 1];      /* calls: each controller call's duration [ns] */
  long calls;
  long missed;                                 /* periods whose work ended after their deadline */
  long fault_periods;                          /* periods with a non-zero fault code */
  long fault_events;                           /* changes of the fault code */
} Outputs;

static void usage(FILE *fp, const char *prog) {
  fprintf(fp,
          "usage: %s --task NAME [--scheme pcvcc|min-norm] [--plant NAME] [--out FILE] [--timing FILE]\n"
          "       %*s [--steps N] [--realtime] [--log-every N] [--binary] [--stop-on-fault]\n"
          "       %*s [--inject-nan T:INPUT:I] [--freeze T:N]\n"
          "       %s --list | --help\n"
          "Runs a task of model '%s' closed loop at %g Hz and writes its log as CSV.\n"
          "  --task NAME      the task (see --list)\n"
          "  --scheme S       pcvcc (default) or min-norm\n"
          "  --plant NAME     the plant of the config's plant table to run against (default: ideal;\n"
          "                   see --list); the law is told that plant's controller settings\n"
          "  --out FILE       the log CSV (default: - for stdout), written atomically\n"
          "  --timing FILE    controller call times and missed deadlines as JSON\n"
          "  --steps N        run only the first N periods (default: the task's duration)\n"
          "  --realtime       pace each period on the monotonic clock and count missed deadlines\n"
          "  --log-every N    write every N-th row of the log (and the last; default 1)\n"
          "  --binary         write the log as raw doubles in the host's byte order, the rows one\n"
          "                   after another, no header (a reader that follows a pipe)\n"
          "  --stop-on-fault  end the run at the first fault (exit 3), the log written up to it\n"
          "  --inject-nan T:INPUT:I  the step's INPUT (q, s, r_p or dr_p) gets a NaN at entry I\n"
          "                   for the one period at time T [s]\n"
          "  --freeze T:N     the sensor freezes for N periods from time T [s]: same q, same seq\n"
          "  --list           list the tasks and the plants and exit\n"
          "Exit status: 0 on success, 2 on bad arguments or refused parameters, 3 when --stop-on-fault\n"
          "ended the run, 1 on any other error.\n",
          prog, (int)strlen(prog), "", (int)strlen(prog), "", prog, PCVCC_MODEL_NAME, PCVCC_RATE_HZ);
}

static int usage_error(const char *prog, const char *what, const char *value) {
  fprintf(stderr, "%s: error: %s%s%s\n", prog, what, value ? ": " : "", value ? value : "");
  usage(stderr, prog);
  return PCVCC_EXIT_USAGE;
}

static void list_tasks(void) {
  int i;
  for (i = 0; i < PCVCC_N_TASKS; ++i)
    printf("%-14s %-9s %g s, %ld periods\n", pcvcc_tasks[i].name, pcvcc_solver_names[pcvcc_tasks[i].solver],
           pcvcc_tasks[i].duration, pcvcc_tasks[i].steps);
  for (i = 0; i < PCVCC_N_PLANTS; ++i) printf("plant %-22s %s\n", pcvcc_plants[i].name, pcvcc_plants[i].description);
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

/* Parses argv into st. Returns -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, Settings *st) {
  const char *prog = argv[0];
  const char *steps_text = NULL;
  int i;
  st->task = NULL;
  st->scheme = 0;
  st->plant = &pcvcc_plants[0];
  st->steps = -1;
  st->realtime = 0;
  st->out = "-";
  st->binary = 0;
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
    } else if (strcmp(a, "--binary") == 0) {
      st->binary = 1;
    } else if (strcmp(a, "--stop-on-fault") == 0) {
      st->stop_on_fault = 1;
    } else if (strcmp(a, "--log-every") == 0 || strcmp(a, "--inject-nan") == 0 || strcmp(a, "--freeze") == 0) {
      const char *v;
      if (!has_value) return usage_error(prog, "missing value after", a);
      v = argv[++i];
      if (strcmp(a, "--log-every") == 0) {
        if (!pcvcc_parse_long(v, 1, 1000000000L, &st->log_every))
          return usage_error(prog, "--log-every needs a whole number >= 1", v);
      } else if (strcmp(a, "--inject-nan") == 0) {
        if (!parse_nan(v, st))
          return usage_error(prog, "--inject-nan needs T:INPUT:I, INPUT one of q, s, r_p, dr_p, I an entry", v);
      } else if (!parse_freeze(v, st)) {
        return usage_error(prog, "--freeze needs T:N, a time [s] and a number of periods >= 1", v);
      }
    } else if (strcmp(a, "--task") == 0 || strcmp(a, "--scheme") == 0 || strcmp(a, "--out") == 0 ||
               strcmp(a, "--timing") == 0 || strcmp(a, "--steps") == 0 || strcmp(a, "--plant") == 0) {
      const char *v;
      if (!has_value) return usage_error(prog, "missing value after", a);
      v = argv[++i];
      if (strcmp(a, "--task") == 0) {
        st->task = pcvcc_find_task(v);
        if (!st->task) return usage_error(prog, "unknown task (see --list)", v);
      } else if (strcmp(a, "--scheme") == 0) {
        st->scheme = pcvcc_find_scheme(v);
        if (st->scheme < 0) return usage_error(prog, "unknown scheme", v);
      } else if (strcmp(a, "--plant") == 0) {
        st->plant = pcvcc_find_plant(v);
        if (!st->plant) return usage_error(prog, "unknown plant (see --list)", v);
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
    if (!pcvcc_parse_long(steps_text, 0, st->task->steps, &n)) {
      fprintf(stderr, "%s: error: --steps needs a whole number from 0 to %ld (the task's periods), got '%s'\n",
              prog, st->task->steps, steps_text);
      usage(stderr, prog);
      return PCVCC_EXIT_USAGE;
    }
    st->steps = n;
  }
  return -1;
}

static int desired_path(const Settings *st, Workspace *ws) {
  return pcvcc_path_at(st->task->path, ws->t, ws->r_p, ws->dr_p, ws->ddr_p, &ws->sim);
}

/* What the sensor delivers in period k: the world's reading unless frozen (same q, same seq), and
 * the injected NaN. */
static int sense(const Settings *st, Workspace *ws, long k) {
  const int frozen = st->freeze_k >= 0 && k >= st->freeze_k && k < st->freeze_k + st->freeze_n;
  double q_meas[PCVCC_NQ], seq, age;
  if (pcvcc_world_read(&ws->world, q_meas, &seq, &age, &ws->sim)) return 1;
  if (!frozen) {
    memcpy(ws->q_meas, q_meas, sizeof ws->q_meas);
    ws->seq = seq; /* the memory starts at zeros: the first fresh seq is 1 */
    ws->age = age;
  }
  ws->mem_in = ws->mem;
  pcvcc_step_in_defaults(&ws->in);
  ws->in.t = ws->t;
  memcpy(ws->in.q, ws->q_meas, sizeof ws->in.q);
  ws->in.seq = ws->seq;
  ws->in.age = ws->age;
  memcpy(ws->in.r_p, ws->r_p, sizeof ws->in.r_p);
  memcpy(ws->in.dr_p, ws->dr_p, sizeof ws->in.dr_p);
  memcpy(ws->in.ddr_p, ws->ddr_p, sizeof ws->in.ddr_p);
  if (k == st->nan_k) {
    double *target = st->nan_input == PCVCC_STEP_IN_Q ? ws->in.q
                     : st->nan_input == PCVCC_STEP_IN_S ? ws->mem_in.s
                     : st->nan_input == PCVCC_STEP_IN_R_P ? ws->in.r_p : ws->in.dr_p;
    target[st->nan_index] = NAN;
  }
  return 0;
}

/* The controller call, timed on its own: nothing else runs between the two clock reads. */
static int control(const Settings *st, Workspace *ws, Outputs *out) {
  long long t0, t1;
  int rc;
  t0 = pcvcc_now_ns();
  rc = pcvcc_step(pcvcc_step_functions[st->task->solver], &ws->in, ws->p, &ws->mem_in, &out->mem_next, &out->step,
                  &ws->work);
  t1 = pcvcc_now_ns();
  out->call_ns[out->calls++] = t1 - t0;
  return rc;
}

static int advance_plant(Workspace *ws, const Outputs *out) {
  const int rc = pcvcc_world_advance(&ws->world, out->step.omega, &ws->sim);
  ws->mem = out->mem_next;
  return rc;
}

/* A row as CSV (17 significant digits: every double read back exactly) or as raw doubles. */
static void write_row(FILE *fp, const double row[PCVCC_LOG_N_COLUMNS], int binary) {
  int i;
  if (binary) {
    fwrite(row, sizeof row[0], PCVCC_LOG_N_COLUMNS, fp);
    return;
  }
  for (i = 0; i < PCVCC_LOG_N_COLUMNS; ++i) fprintf(fp, i ? ",%.17g" : "%.17g", row[i]);
  fputc('\n', fp);
}

/* One log row: what it holds is the generated row writer's (pcvcc/tasks/log.py's schema, in
   PCVCC_LOG_HEADER's order); how it is written, write_row's. 0, or the writer's status. */
static int log_row(FILE *fp, Workspace *ws, const Outputs *out, int binary) {
  if (pcvcc_log_row_of(ws->t, ws->world.q, ws->mem.s, out->step.omega, ws->r, ws->r_p, ws->s_l, out->step.active,
                       out->step.fault, ws->row, &ws->sim))
    return 1;
  write_row(fp, ws->row, binary);
  return 0;
}

static int write_timing(const Settings *st, const Outputs *out, pcvcc_stats s) {
  char tmp[PATH_MAX_LEN];
  FILE *fp = pcvcc_open_file(st->timing, tmp, sizeof tmp);
  if (!fp) {
    fprintf(stderr, "error: cannot open %s: %s\n", st->timing, strerror(errno));
    return 1;
  }
  fprintf(fp,
          "{\n  \"model\": \"%s\",\n  \"task\": \"%s\",\n  \"scheme\": \"%s\",\n  \"plant\": \"%s\",\n  \"period_s\": %.17g,\n"
          "  \"steps\": %ld,\n  \"calls\": %ld,\n  \"realtime\": %s,\n  \"missed_deadlines\": %ld,\n"
          "  \"fault_periods\": %ld,\n  \"fault_events\": %ld,\n"
          "  \"step_ns\": {\"min\": %lld, \"median\": %lld, \"p99\": %lld, \"max\": %lld}\n}\n",
          PCVCC_MODEL_NAME, st->task->name, pcvcc_scheme_names[st->scheme], st->plant->name, PCVCC_PERIOD, st->steps,
          out->calls, st->realtime ? "true" : "false", out->missed, out->fault_periods, out->fault_events,
          s.min, s.median, s.p99, s.max);
  return pcvcc_finish_file(fp, st->timing, tmp, 1);
}

/* Every change of the fault code goes to stderr with its time: onsets and recoveries. */
static void report_fault(Outputs *out, double t, long k, int code, int previous) {
  char words[256];
  out->fault_events++;
  pcvcc_fault_words(code, words, sizeof words);
  fprintf(stderr, "%s: t = %.6f s (k = %ld): fault code %d (was %d): %s%s\n", PCVCC_MODEL_NAME, t, k, code,
          previous, code == 0 ? "cleared" : words, code & PCVCC_FAULT_STOPPING ? "; robot stopped" : "");
}

/* The closed loop; run_python's loop in C. Returns 0, EXIT_FAULT when --stop-on-fault ended it,
   or 1 after reporting a failure. */
static int run(const Settings *st, Workspace *ws, Outputs *out, FILE *log) {
  const long long start = pcvcc_now_ns();
  int last_fault = 0;
  long k;
  int refused, first = 0;
  memcpy(ws->p, st->task->p[st->scheme], sizeof ws->p);
  memcpy(ws->p + PCVCC_P_CTL, st->plant->ctl, sizeof st->plant->ctl); /* what the law is told */
  refused = pcvcc_params_refused(ws->p, &first, &ws->work);  /* checked once, when set */
  if (refused != 0) {
    char words[256];
    pcvcc_param_words(first, words, sizeof words);
    fprintf(stderr, "%s: error: task %s on plant %s: %d parameter entries are refused, the first %s (it is %g)\n",
            PCVCC_MODEL_NAME, st->task->name, st->plant->name, refused, words, ws->p[first]);
    return PCVCC_EXIT_USAGE;
  }
  pcvcc_memory_reset(&ws->mem);
  ws->seq = 0.0;
  ws->age = -1.0;
  if (pcvcc_world_reset(&ws->world, st->plant, st->task->q0, &ws->sim)) {
    fprintf(stderr, "error: the generated sensor failed at the start\n");
    return 1;
  }
  out->calls = 0;
  out->missed = 0;
  out->fault_periods = 0;
  out->fault_events = 0;
  if (!st->binary) fprintf(log, "%s\n", PCVCC_LOG_HEADER);
  for (k = 0; k <= st->steps; ++k) {
    int code;
    ws->t = ws->world.t; /* k h, or the sum of the jittered periods: the controller reads the true time */
    if (pcvcc_world_measure(ws->world.q, ws->r, ws->s_l, &ws->sim) || desired_path(st, ws) || sense(st, ws, k)) {
      fprintf(stderr, "error: a generated function failed at k = %ld (t = %g s)\n", k, ws->t);
      return 1;
    }
    if (control(st, ws, out)) {
      fprintf(stderr, "error: the controller step failed at k = %ld (t = %g s)\n", k, ws->t);
      return 1;
    }
    code = (int)out->step.fault;
    if (code) out->fault_periods++;
    if (code != last_fault) report_fault(out, ws->t, k, code, last_fault);
    if ((k % st->log_every == 0 || k == st->steps || (code && st->stop_on_fault)) &&
        log_row(log, ws, out, st->binary)) {
      fprintf(stderr, "error: the log row failed at k = %ld\n", k);
      return 1;
    }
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
        const long long deadline = start + llround((double)(k + 1) * PCVCC_PERIOD * (double)PCVCC_NS_PER_S);
        if (pcvcc_now_ns() > deadline) out->missed++;
        pcvcc_sleep_until(deadline);
      }
    }
  }
  return 0;
}

/* The run's memory: fixed size from the generated header, static (call_ns is too large for a stack). */
static Settings settings;
static Workspace work;
static Outputs outputs;

int main(int argc, char **argv) {
  char tmp[PATH_MAX_LEN];
  FILE *log;
  pcvcc_stats s;
  int rc = parse_args(argc, argv, &settings);
  if (rc >= 0) return rc;
  log = pcvcc_open_file(settings.out, tmp, sizeof tmp);
  if (!log) {
    fprintf(stderr, "%s: error: cannot open %s: %s\n", argv[0], settings.out, strerror(errno));
    return 1;
  }
  rc = run(&settings, &work, &outputs, log);
  /* a fault stop still keeps the log: it is complete up to the faulty period; a run that did not
     start (refused parameters: PCVCC_EXIT_USAGE) discards it and keeps its own exit status */
  if (pcvcc_finish_file(log, settings.out, tmp, rc == 0 || rc == EXIT_FAULT) != 0 &&
      (rc == 0 || rc == EXIT_FAULT))
    return 1;
  if (rc != 0) return rc;
  s = pcvcc_stats_of(outputs.call_ns, outputs.calls);
  /* an unpaced run's slowest calls are the OS preempting the process, not the step: the
     p99.9 (nearest rank; call_ns is sorted now) says what the step itself costs at worst */
  fprintf(stderr,
          "%s: %s (%s), %ld controller calls: min %.3f us, median %.3f us, p99 %.3f us, p99.9 %.3f us, "
          "max %.3f us%s; %s\n",
          PCVCC_MODEL_NAME, settings.task->name, pcvcc_scheme_names[settings.scheme], outputs.calls,
          1e-3 * (double)s.min, 1e-3 * (double)s.median, 1e-3 * (double)s.p99,
          1e-3 * (double)outputs.call_ns[outputs.calls > 0 ? (outputs.calls * 999 + 999) / 1000 - 1 : 0],
          1e-3 * (double)s.max, settings.realtime ? "" : " (unpaced: the max is the OS preempting the run, not the step)",
          settings.realtime ? (outputs.missed ? "DEADLINES MISSED (see --timing)" : "no missed deadlines")
                            : "not paced");
  if (settings.realtime && outputs.missed)
    fprintf(stderr, "%s: %ld of %ld periods missed their deadline\n", PCVCC_MODEL_NAME, outputs.missed,
            settings.steps);
  return settings.timing ? write_timing(&settings, &outputs, s) : 0;
}
