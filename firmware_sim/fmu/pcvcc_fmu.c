/* pcvcc_fmu.c: see pcvcc_fmu.h. */
#include "pcvcc_fmu.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

PCVCC_STATIC_ASSERT(q_is_the_step_input, PCVCC_FMU_N_Q == PCVCC_STEP_IN_Q_SIZE && PCVCC_FMU_N_AGE == 1);
PCVCC_STATIC_ASSERT(path_inputs_feed_step, PCVCC_FMU_N_R_P == PCVCC_STEP_IN_R_P_SIZE &&
                    PCVCC_FMU_N_DR_P == PCVCC_STEP_IN_DR_P_SIZE && PCVCC_FMU_N_DDR_P == PCVCC_STEP_IN_DDR_P_SIZE);
PCVCC_STATIC_ASSERT(p_is_the_step_input, PCVCC_FMU_N_P == PCVCC_NP);
PCVCC_STATIC_ASSERT(s_is_the_steps, PCVCC_FMU_N_S == PCVCC_STEP_IN_S_SIZE);
PCVCC_STATIC_ASSERT(outputs_are_the_steps, PCVCC_FMU_N_OMEGA == PCVCC_STEP_OUT_OMEGA_SIZE &&
                    PCVCC_FMU_N_ACTIVE == PCVCC_STEP_OUT_ACTIVE_SIZE);
PCVCC_STATIC_ASSERT(default_task_exists, PCVCC_FMU_DEFAULT_TASK >= 1 && PCVCC_FMU_DEFAULT_TASK <= PCVCC_N_TASKS);

#define FMU_ROW(name, type, field, offset, count, access, has_range, lo, hi, allowed) \
  {name, FMU_T_##type, FMU_F_##field, offset, count, FMU_A_##access, has_range, lo, hi, allowed},
const fmu_variable fmu_variables[PCVCC_FMU_N_VARIABLES] = {PCVCC_FMU_VARIABLES(FMU_ROW)};

/* ------------------------------------------------------------------------------------------
 * Logging and checks */

/* ------------------------------------------------------------------------------------------
 * Life cycle */

/* The start values, from the task table (the XML's come from the same resolved data): the
 * default task's pose, its hands' points as the path inputs, its parameters. */
static void set_start_values(fmu_state *st) {
  const pcvcc_task *task = &pcvcc_tasks[PCVCC_FMU_DEFAULT_TASK - 1];
  memset(st, 0, sizeof *st);
  st->phase = FMU_INSTANTIATED;
  memcpy(st->set.q, task->q0, sizeof st->set.q);
  memcpy(st->set.r_p, task->r0, sizeof st->set.r_p);
  memcpy(st->set.p, task->p[PCVCC_FMU_SCHEME_PCVCC], sizeof st->set.p);
  st->set.age = -1.0; /* unknown: the configured delay */
  st->set.task = PCVCC_FMU_TASK_START; /* 0 (inputs) unless exported for a task */
}

void fmu_init(fmu_core *c, const char *name, int logging_on, fmu_emit_fn emit, fmu_alloc_fn alloc,
              fmu_free_fn release, void *env) {
  memset(c, 0, sizeof *c);
  c->emit = emit;
  c->alloc = alloc;
  c->release = release;
  c->env = env;
  strncpy(c->name, name, sizeof c->name - 1);
  c->categories = logging_on ? PCVCC_FMU_CATEGORIES_LOGGING_ON : 0u;
  set_start_values(&c->st);
}

void fmu_reset(fmu_core *c) { set_start_values(&c->st); } /* the logging settings stay */

/* The index of the first sample instant at or after t (an instant within the tolerance before
   t counts as at it); + 0.0 turns ceil's -0 (of a t just below 0) into the harness's t = 0. */
static double first_instant(double t) { return ceil(t / PCVCC_PERIOD - PCVCC_FMU_TIME_TOLERANCE) + 0.0; }

static int on_grid(double t) { return fabs(t) / PCVCC_PERIOD < PCVCC_FMU_GRID_PERIODS; } /* NaN: 0 */

fmu_status fmu_setup(fmu_core *c, const char *fn, double start_time) {
  if (!on_grid(start_time)) {
    FMU_ERROR_LOG(c, "%s: startTime = %.17g s is not a finite time within %.0f periods h = %g s", fn, start_time,
                  PCVCC_FMU_GRID_PERIODS, PCVCC_PERIOD);
    return FMU_ERROR;
  }
  c->st.dyn.time = start_time;
  c->st.dyn.k_next = first_instant(start_time);
  return FMU_OK;
}

/* 0 when p passes the generated check; else logs (Error) which entry is refused and why. */
static int params_refused(fmu_core *c, const char *fn, const double *p, const char *when) {
  char words[160];
  int first = 0;
  const int refused = pcvcc_params_refused(p, &first, &c->ws.work);
  if (refused == 0) return 0;
  if (refused < 0) {
    FMU_ERROR_LOG(c, "%s: the generated parameter check failed", fn);
    return 1;
  }
  pcvcc_param_words(first, words, sizeof words);
  /* words is "<name>[<entry>] [<unit>]: allowed <range>" (or the fixed-geometry build's value) */
  FMU_ERROR_LOG(c, "%s: parameter p[%d] = %.17g is refused: %s%s%s", fn, first, p[first], words,
                refused > 1 ? "; and others" : "", when);
  return 1;
}

fmu_status fmu_exit_initialization(fmu_core *c, const char *fn) {
  if (params_refused(c, fn, c->st.set.p, ": set it within its range before exiting initialization mode"))
    return FMU_ERROR;
  /* outputs before the first sample instant: at rest, healthy (zeros from the start values) */
  c->st.dyn.seq_ref = c->st.set.seq;
  c->st.phase = FMU_STEP_MODE;
  return FMU_OK;
}

/* ------------------------------------------------------------------------------------------
 * Stepping */

/* One controller step at time t (the sample instant k h, or output_hold = point: the
 * communication point) with the held settings, its command held for `periods` periods; 0 or the
 * generated code's status. */
static int step_at(fmu_core *c, double t, double k, double periods) {
  fmu_state *st = &c->st;
  fmu_workspace *ws = &c->ws;
  pcvcc_step_in *in = &ws->in;
  const int step_index = st->set.solver == PCVCC_FMU_SOLVER_TRACKING ? PCVCC_FMU_STEP_TRACKING
                         : st->set.solver == PCVCC_FMU_SOLVER_ADJUST ? PCVCC_FMU_STEP_ADJUST
                         : st->set.task > 0 ? pcvcc_tasks[st->set.task - 1].solver
                                            : PCVCC_FMU_STEP_TRACKING;
  int rc, i;
  pcvcc_step_in_defaults(in);
  in->t = t; /* the harness's t */
  if (st->set.task > 0) {
    rc = pcvcc_path_at(pcvcc_tasks[st->set.task - 1].path, in->t, in->r_p, in->dr_p, in->ddr_p, &ws->sim);
    if (rc) return rc;
  } else {
    memcpy(in->r_p, st->set.r_p, sizeof in->r_p);
    memcpy(in->dr_p, st->set.dr_p, sizeof in->dr_p);
    memcpy(in->ddr_p, st->set.ddr_p, sizeof in->ddr_p);
  }
  if (!st->dyn.armed && st->set.seq != st->dyn.seq_ref) {
    st->dyn.armed = 1;
    fmu_log(c, FMU_OK, PCVCC_FMU_CAT_EVENTS, "t = %.6f s: seq changed (%d, was %d): the stale-sensor check is armed",
            in->t, st->set.seq, st->dyn.seq_ref);
  }
  memcpy(in->q, st->set.q, sizeof in->q);
  in->age = st->set.age;
  /* armed: the master's seq tells a fresh measurement; not armed: a value new every instant that
     no Integer seq can take, so every instant is fresh */
  in->seq = st->dyn.armed ? (double)st->set.seq : k + 0.5;
  in->hold = periods; /* output_hold = instant: 1, the next instant replaces it */
  rc = pcvcc_step(pcvcc_step_functions[step_index], in, st->set.p, &st->dyn.mem, &ws->next, &ws->out, &ws->work);
  if (rc) return rc;
  st->dyn.mem = ws->next;
  memcpy(st->out.omega, ws->out.omega, sizeof st->out.omega);
  st->out.track_err = ws->out.track_err;
  st->out.fault = (int)ws->out.fault;
  for (i = 0; i < PCVCC_FMU_N_ACTIVE; ++i) st->out.active[i] = (int)ws->out.active[i];
  return 0;
}

fmu_status fmu_do_step(fmu_core *c, const char *fn, double tc, double H, fmu_status end_status, int early,
                       fmu_step_result *result) {
  fmu_state *st = &c->st;
  const double tol = PCVCC_FMU_TIME_TOLERANCE * PCVCC_PERIOD;
  fmu_status status = FMU_OK;
  const int point = st->set.output_hold == PCVCC_FMU_OUTPUT_HOLD_POINT;
  int points = 1;           /* output_hold = point: one step per doStep */
  double t_end, hold = 1.0; /* the periods each command is held */
  char words[160];
  result->terminate = 0;
  result->reached = st->dyn.time;
  if (st->dyn.ended) {
    FMU_ERROR_LOG(c, "%s: the FMU ended the run at t = %.6f s (a stopping fault, on_fault = end): call Terminate or "
                  "Reset, or roll back with SetFMUstate", fn, st->dyn.time);
    return FMU_ERROR;
  }
  /* FMI 2.0 4.2.2, FMI 3.0 4.2.1: the step size must be > 0 */
  if (!(H > 0.0) || !on_grid(H)) {
    FMU_ERROR_LOG(c, "%s: communicationStepSize = %.17g s must be positive and finite", fn, H);
    return FMU_ERROR;
  }
  /* the communication point must be the FMU's time (the previous t_c + H, or the start); the
     master's value then counts, so that the two clocks cannot drift apart */
  if (!(fabs(tc - st->dyn.time) <= tol)) {
    FMU_ERROR_LOG(c, "%s: currentCommunicationPoint = %.17g s is not the FMU's time %.17g s (the end of the previous "
                  "step, or the start time)", fn, tc, st->dyn.time);
    return FMU_ERROR;
  }
  t_end = tc + H;
  if (!on_grid(t_end)) {
    FMU_ERROR_LOG(c, "%s: t = %.17g s is past the %.0f periods h = %g s the sample grid holds exactly", fn, t_end,
                  PCVCC_FMU_GRID_PERIODS, PCVCC_PERIOD);
    return FMU_ERROR;
  }
  if (st->set.output_hold == PCVCC_FMU_OUTPUT_HOLD_STEP) {
    /* one command for the whole step: the step must start at an instant and span whole periods */
    hold = floor(H / PCVCC_PERIOD + 0.5);
    if (!(fabs(tc - st->dyn.k_next * PCVCC_PERIOD) <= tol) || hold < 1.0 ||
        !(fabs(H - hold * PCVCC_PERIOD) <= tol)) {
      FMU_ERROR_LOG(c, "%s: output_hold = step needs a doStep of a whole number of periods h = %g s from a sample "
                    "instant; got t_c = %.17g s, H = %.17g s", fn, PCVCC_PERIOD, tc, H);
      return FMU_ERROR;
    }
  }
  /* every sample instant in [t_c, t_c + H), each one period, the inputs held (output_hold = step:
     the first one only, its command held for the step's `hold` periods; output_hold = point: one
     step at t_c itself, designed for one period, whatever H: a master loop that jitters) */
  while (point ? points-- > 0 : st->dyn.k_next * PCVCC_PERIOD < t_end - tol) {
    const double k = st->dyn.k_next;
    const double t = point ? tc : k * PCVCC_PERIOD;
    const int previous = st->out.fault;
    int rc = step_at(c, t, k, hold);
    if (rc) {
      st->phase = FMU_ERROR_STATE;
      FMU_ERROR_LOG(c, "%s: the generated step returned %d at t = %.17g s", fn, rc, t);
      return FMU_ERROR;
    }
    st->dyn.k_next = point ? first_instant(t_end) : k + hold;
    if (st->out.fault != previous) {
      pcvcc_fault_words(st->out.fault, words, sizeof words);
      fmu_log(c, FMU_OK, PCVCC_FMU_CAT_EVENTS, "t = %.6f s: fault code %d (was %d): %s", t,
              st->out.fault, previous, words);
    }
    if ((st->out.fault & PCVCC_FAULT_STOPPING) && !(previous & PCVCC_FAULT_STOPPING)) { /* a stop begins */
      pcvcc_fault_words(st->out.fault & PCVCC_FAULT_STOPPING, words, sizeof words);
      if (st->set.on_fault == PCVCC_FMU_ON_FAULT_END) {
        st->dyn.ended = 1;
        st->dyn.time = early ? t : t_end;
        result->terminate = 1;
        result->reached = st->dyn.time;
        fmu_log(c, end_status, end_status == FMU_DISCARD ? PCVCC_FMU_CAT_DISCARD : PCVCC_FMU_CAT_EVENTS,
                "%s: fault code %d (%s) at t = %.6f s: the robot is stopped (omega = 0) and the FMU ends the run "
                "there (on_fault = end)", fn, st->out.fault, words, t);
        return end_status;
      }
      status = FMU_WARNING;
      fmu_log(c, FMU_WARNING, PCVCC_FMU_CAT_WARNING, "%s: fault code %d (%s) at t = %.6f s: the robot is stopped "
              "(omega = 0) while it lasts; the run goes on (on_fault = continue)", fn, st->out.fault, words,
              t);
    }
  }
  st->dyn.time = t_end;
  result->reached = t_end;
  return status;
}

/* ------------------------------------------------------------------------------------------
 * Variables */

static double *real_slot(fmu_state *st, const fmu_variable *v, int i) {
  switch (v->field) {
    case FMU_F_TIME: return &st->dyn.time;
    case FMU_F_Q: return &st->set.q[v->offset + i];
    case FMU_F_AGE: return &st->set.age;
    case FMU_F_R_P: return &st->set.r_p[v->offset + i];
    case FMU_F_DR_P: return &st->set.dr_p[v->offset + i];
    case FMU_F_DDR_P: return &st->set.ddr_p[v->offset + i];
    case FMU_F_P: return &st->set.p[v->offset + i];
    case FMU_F_OMEGA: return &st->out.omega[v->offset + i];
    case FMU_F_TRACK_ERR: return &st->out.track_err;
    default: return &st->dyn.mem.s[v->offset + i];
  }
}

static int *integer_slot(fmu_state *st, const fmu_variable *v, int i) {
  switch (v->field) {
    case FMU_F_SEQ: return &st->set.seq;
    case FMU_F_TASK: return &st->set.task;
    case FMU_F_SOLVER: return &st->set.solver;
    case FMU_F_ON_FAULT: return &st->set.on_fault;
    case FMU_F_OUTPUT_HOLD: return &st->set.output_hold;
    case FMU_F_FAULT: return &st->out.fault;
    case FMU_F_ACTIVE: return &st->out.active[v->offset + i];
    default: return NULL; /* FMU_F_P: a count, kept in p */
  }
}

static const char *type_name(fmu_type t) {
  return t == FMU_T_REAL ? "Real" : t == FMU_T_INTEGER ? "Integer" : "Enumeration";
}

/* 1 when every variable of vr[] exists, is of an accepted type, may be set now (`setting`), and
 * their entries add up to n_values; 0 after logging otherwise. */
static int lookup(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr, size_t n_values,
                  int setting) {
  size_t i, total = 0;
  for (i = 0; i < nvr; ++i) {
    const fmu_variable *v;
    if (vr[i] >= PCVCC_FMU_N_VARIABLES) {
      FMU_ERROR_LOG(c, "%s: no variable has value reference %u (0..%d)", fn, vr[i], PCVCC_FMU_N_VARIABLES - 1);
      return 0;
    }
    v = &fmu_variables[vr[i]];
    if (!(types & (1u << v->type))) {
      FMU_ERROR_LOG(c, "%s: %s (value reference %u) is of type %s", fn, v->name, vr[i], type_name(v->type));
      return 0;
    }
    if (setting) {
      const char *why = v->access == FMU_A_OUTPUT ? "an output"
                        : v->access == FMU_A_LOCAL ? "internal"
                        : v->access == FMU_A_INDEPENDENT ? "the independent variable" : NULL;
      if (why) {
        FMU_ERROR_LOG(c, "%s: %s (value reference %u) is %s, not settable", fn, v->name, vr[i], why);
        return 0;
      }
      if (v->access == FMU_A_FIXED && !(c->st.phase & (FMU_INSTANTIATED | FMU_INITIALIZATION))) {
        FMU_ERROR_LOG(c, "%s: %s is a fixed parameter: set it before exiting initialization mode", fn, v->name);
        return 0;
      }
    }
    total += (size_t)v->count;
  }
  if (total != n_values) {
    FMU_ERROR_LOG(c, "%s: the value references name %lu values, nValues is %lu", fn, (unsigned long)total,
                  (unsigned long)n_values);
    return 0;
  }
  return 1;
}

fmu_status fmu_get_reals(fmu_core *c, const char *fn, const unsigned int vr[], size_t nvr, double values[],
                         size_t n_values) {
  size_t i, at = 0;
  int j;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, 1u << FMU_T_REAL, vr, nvr, n_values, 0)) return FMU_ERROR;
  for (i = 0; i < nvr; ++i)
    for (j = 0; j < fmu_variables[vr[i]].count; ++j) values[at++] = *real_slot(&c->st, &fmu_variables[vr[i]], j);
  return FMU_OK;
}

/* In step mode, a set of a tunable parameter is checked with the whole vector as it would be
 * (out of range: Error, the previous values kept); before, the check waits for the exit from
 * initialization mode, when the master has set them all. 1 when the new p is refused. */
static int tunables_refused(fmu_core *c, const char *fn, const double *p_new) {
  if (!(c->st.phase & FMU_STEP_MODE)) return 0;
  return params_refused(c, fn, p_new, "; the previous value is kept");
}

/* All values are checked before any is stored: a refused call changes nothing. */
fmu_status fmu_set_reals(fmu_core *c, const char *fn, const unsigned int vr[], size_t nvr, const double values[],
                         size_t n_values) {
  fmu_status status = FMU_OK;
  double p_new[PCVCC_FMU_N_P];
  size_t i, at = 0;
  int j, sets_p = 0;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, 1u << FMU_T_REAL, vr, nvr, n_values, 1)) return FMU_ERROR;
  memcpy(p_new, c->st.set.p, sizeof p_new);
  for (i = 0; i < nvr; ++i) {
    const fmu_variable *v = &fmu_variables[vr[i]];
    for (j = 0; j < v->count; ++j, ++at) {
      if (v->field == FMU_F_P) {
        p_new[v->offset + j] = values[at];
        sets_p = 1;
      }
    }
  }
  if (sets_p && tunables_refused(c, fn, p_new)) return FMU_ERROR;
  for (i = 0, at = 0; i < nvr; ++i) {
    const fmu_variable *v = &fmu_variables[vr[i]];
    for (j = 0; j < v->count; ++j, ++at) {
      *real_slot(&c->st, v, j) = values[at];
      if (!isfinite(values[at]) && v->field != FMU_F_P) { /* kept: the step's fault handling is the only one */
        fmu_log(c, FMU_WARNING, PCVCC_FMU_CAT_WARNING, "%s: %s%s = %g is not finite: a controller step that uses it "
                "stops the robot (omega = 0, fault %d: non-finite input)", fn, v->name,
                v->count > 1 ? " (an entry)" : "", values[at], PCVCC_FAULT_INPUT);
        status = FMU_WARNING;
      }
    }
  }
  return status;
}

fmu_status fmu_get_integers(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr,
                            void *values, size_t n_values, fmu_store_fn store) {
  size_t i, at = 0;
  int j;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, types, vr, nvr, n_values, 0)) return FMU_ERROR;
  for (i = 0; i < nvr; ++i) {
    const fmu_variable *v = &fmu_variables[vr[i]];
    for (j = 0; j < v->count; ++j) {
      const int *slot = integer_slot(&c->st, v, j);
      store(values, at++, slot ? (long long)*slot : (long long)c->st.set.p[v->offset]);
    }
  }
  return FMU_OK;
}

fmu_status fmu_set_integers(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr,
                            const void *values, size_t n_values, fmu_load_fn load) {
  double p_new[PCVCC_FMU_N_P];
  size_t i, at = 0;
  int j, sets_p = 0;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, types, vr, nvr, n_values, 1)) return FMU_ERROR;
  memcpy(p_new, c->st.set.p, sizeof p_new);
  for (i = 0; i < nvr; ++i) {
    const fmu_variable *v = &fmu_variables[vr[i]];
    for (j = 0; j < v->count; ++j, ++at) {
      const long long x = load(values, at);
      if ((v->has_range && (x < v->min || x > v->max)) || x < -2147483647LL - 1 || x > 2147483647LL) {
        FMU_ERROR_LOG(c, "%s: %s = %lld is not allowed (%s)", fn, v->name, x, v->has_range ? v->allowed : "an int");
        return FMU_ERROR;
      }
      if (!integer_slot(&c->st, v, j)) {
        p_new[v->offset] = (double)x;
        sets_p = 1;
      }
    }
  }
  if (sets_p && tunables_refused(c, fn, p_new)) return FMU_ERROR;
  for (i = 0, at = 0; i < nvr; ++i) {
    const fmu_variable *v = &fmu_variables[vr[i]];
    for (j = 0; j < v->count; ++j, ++at) {
      int *slot = integer_slot(&c->st, v, j);
      const long long x = load(values, at);
      if (slot) *slot = (int)x;
      else c->st.set.p[v->offset] = (double)x; /* a count: p carries it as a double */
    }
  }
  return FMU_OK;
}

/* ------------------------------------------------------------------------------------------
 * FMU states */

static int in_range(int x, int lo, int hi) { return x >= lo && x <= hi; }

static int whole(double x) { return isfinite(x) && floor(x) == x; }

const char *fmu_state_problem(fmu_core *c, const fmu_state *st, char *why, size_t size) {
  const unsigned phase = (unsigned)st->phase;
  const fmu_settings *set = &st->set;
  const fmu_dynamics *dyn = &st->dyn;
  int i, first = 0;
  if (!(phase & FMU_ANY_PHASE) || (phase & (phase - 1u)) != 0) return "its phase is none of the FMU's";
  if (!in_range(set->task, 0, PCVCC_N_TASKS)) return "its task is out of range";
  if (!in_range(set->solver, 0, PCVCC_FMU_SOLVER_ADJUST)) return "its solver is out of range";
  if (!in_range(set->on_fault, 0, PCVCC_FMU_ON_FAULT_END)) return "its on_fault is out of range";
  if (!in_range(set->output_hold, 0, PCVCC_FMU_OUTPUT_HOLD_POINT)) return "its output_hold is out of range";
  if (!on_grid(dyn->time)) return "its time is not finite or is past the sample grid";
  if (!whole(dyn->k_next) || !on_grid(dyn->k_next * PCVCC_PERIOD)) return "its next sample instant is no instant";
  /* the next instant is the first at or after the time, but at the instant a run ended */
  if (!dyn->ended && dyn->k_next != first_instant(dyn->time))
    return "its next sample instant does not follow its time";
  if (!in_range(dyn->armed, 0, 1) || !in_range(dyn->ended, 0, 1)) return "its seq arming or end flag is not 0 or 1";
  if (!in_range(st->out.fault, 0, 2 * PCVCC_FAULT_STOPPING + 1)) return "its fault output is no fault code";
  for (i = 0; i < PCVCC_FMU_N_ACTIVE; ++i)
    if (!in_range(st->out.active[i], -1, 1)) return "its active output is not -1, 0 or 1";
  if (!(st->out.track_err >= 0.0 && st->out.track_err <= 1e300)) return "its tracking error is not a distance";
  for (i = 0; i < PCVCC_FMU_N_OMEGA; ++i)
    if (!(fabs(st->out.omega[i]) <= 1e300)) return "its command output is not finite";
  /* parameters once they were checked (they are checked on leaving initialization mode) */
  if (!(phase & (FMU_INSTANTIATED | FMU_INITIALIZATION)) && pcvcc_params_refused(set->p, &first, &c->ws.work) != 0) {
    char words[160];
    pcvcc_param_words(first, words, sizeof words);
    snprintf(why, size, "its parameter %s is refused", words);
    return why;
  }
  if (pcvcc_memory_refused(&dyn->mem, &first, &c->ws.work) != 0) {
    snprintf(why, size, "its controller memory (entry %d) is not one the step writes", first);
    return why;
  }
  return NULL;
}

