/* plant_fmu.c: see plant_fmu.h. */
#include "plant_fmu.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

PCVCC_STATIC_ASSERT(default_task_exists, PCVCC_FMU_DEFAULT_TASK >= 1 && PCVCC_FMU_DEFAULT_TASK <= PCVCC_N_TASKS);

#define PLANT_ROW(name, type, field, offset, count, access, lo, hi, allowed) \
  {name, FMU_T_##type, PF_F_##field, offset, count, FMU_A_##access, lo, hi, allowed},
const plant_variable plant_variables[PCVCC_FMU_N_VARIABLES] = {PCVCC_FMU_VARIABLES(PLANT_ROW)};

/* ------------------------------------------------------------------------------------------
 * Life cycle */

/* The start values (the XML's come from the same data): the ideal plant at the default task's start. */
static void set_start_values(fmu_state *st) {
  int i;
  memset(st, 0, sizeof *st);
  st->phase = FMU_INSTANTIATED;
  memcpy(st->set.q0, pcvcc_tasks[PCVCC_FMU_DEFAULT_TASK - 1].q0, sizeof st->set.q0);
  for (i = 0; i < PCVCC_N_OMEGA; ++i) st->set.vel_limit[i] = PCVCC_FMU_NO_LIMIT;
  st->set.seed = 1;
  st->out.age = -1.0;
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

void fmu_reset(fmu_core *c) { set_start_values(&c->st); }

/* The index of the first actuation instant (k + 1/2) h at or after t; the world starts at t = 0 (its
   first period is [0, h]), so a run started earlier waits for it: k >= 0. */
static double first_instant(double t) {
  const double k = ceil(t / PCVCC_PERIOD - 0.5 - PCVCC_FMU_TIME_TOLERANCE) + 0.0;
  return k > 0.0 ? k : 0.0;
}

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

/* The plant the settings make: pcvcc/tasks/world.py's world_parameters, in C. */
static void make_spec(const plant_settings *set, pcvcc_plant_spec *spec) {
  const double dt_half = PCVCC_PERIOD / (2 * PCVCC_PLANT_SUBSTEPS);
  int i;
  memset(spec, 0, sizeof *spec);
  spec->name = "fmu";
  spec->description = "the plant FMU's parameters";
  spec->age_min = set->age_min;
  spec->age_max = set->age_max;
  spec->age_known = set->age_known;
  spec->dropout_every = set->dropout_every;
  spec->dropout_min = set->dropout_min;
  spec->dropout_max = set->dropout_max;
  spec->jitter = set->jitter;
  spec->seed = (unsigned long long)set->seed;
  for (i = 0; i < PCVCC_N_OMEGA; ++i) {
    spec->w[PCVCC_W_LAG_HALF + i] = set->lag[i] > 0 ? exp(-dt_half / set->lag[i]) : 0.0;
    spec->w[PCVCC_W_VEL_LIMIT + i] = set->vel_limit[i];
    spec->w[PCVCC_W_ACCEL + i] = set->accel[i];
  }
  spec->w[PCVCC_W_SLIP] = set->slip;
  for (i = 0; i < PCVCC_NQ; ++i) {
    spec->w[PCVCC_W_ENC_RES + i] = set->enc_res[i];
    spec->w[PCVCC_W_NOISE + i] = set->noise[i];
  }
  spec->w[PCVCC_W_ODOMETRY] = set->odometry ? 1.0 : 0.0;
}

/* The outputs of the world as it is now, with `reading` its last reading. */
static int store_outputs(fmu_core *c, const double *reading, double seq, double age) {
  fmu_state *st = &c->st;
  double s_l[PCVCC_MEASURE_OUT_S_L_SIZE];
  memcpy(st->out.q, st->dyn.world.q, sizeof st->out.q);
  memcpy(st->out.v, st->dyn.world.v, sizeof st->out.v);
  memcpy(st->out.q_meas, reading, sizeof st->out.q_meas);
  st->out.seq = (int)seq;
  st->out.age = age;
  return pcvcc_world_measure(st->dyn.world.q, st->out.r, s_l, &c->sim);
}

/* Why the parameters do not go together (NULL: they do). */
static const char *settings_problem(const plant_settings *set) {
  if (set->age_min > set->age_max) return "age_min is above age_max";
  if (set->dropout_every > 0 && set->dropout_min > set->dropout_max) return "dropout_min is above dropout_max";
  if (set->dropout_every > 0 && set->dropout_max >= set->dropout_every)
    return "dropout_max must be below dropout_every (a dropout shorter than the interval between two)";
  return NULL;
}

/* The world reset at q0 and its first reading, as leaving initialization mode makes them. */
static int start_world(fmu_core *c) {
  fmu_state *st = &c->st;
  double reading[PCVCC_NQ], seq, age;
  make_spec(&st->set, &st->dyn.spec);
  if (pcvcc_world_reset(&st->dyn.world, &st->dyn.spec, st->set.q0, &c->sim)) return 1;
  if (pcvcc_world_read(&st->dyn.world, reading, &seq, &age, &c->sim)) return 1;
  return store_outputs(c, reading, seq, age);
}

fmu_status fmu_exit_initialization(fmu_core *c, const char *fn) {
  const char *problem = settings_problem(&c->st.set);
  if (problem) {
    FMU_ERROR_LOG(c, "%s: the parameters do not go together: %s; set them right before exiting initialization "
                  "mode", fn, problem);
    return FMU_ERROR;
  }
  if (start_world(c)) {
    c->st.phase = FMU_ERROR_STATE;
    FMU_ERROR_LOG(c, "%s: the generated sensor failed on the first reading", fn);
    return FMU_ERROR;
  }
  c->st.phase = FMU_STEP_MODE;
  return FMU_OK;
}

/* ------------------------------------------------------------------------------------------
 * Stepping */

fmu_status fmu_do_step(fmu_core *c, const char *fn, double tc, double H, fmu_status end_status, int early,
                       fmu_step_result *result) {
  fmu_state *st = &c->st;
  const double tol = PCVCC_FMU_TIME_TOLERANCE * PCVCC_PERIOD;
  double t_end, reading[PCVCC_NQ], seq, age;
  UNUSED(end_status);
  UNUSED(early);
  result->terminate = 0;
  result->reached = st->dyn.time;
  if (!(H > 0.0) || !on_grid(H)) {
    FMU_ERROR_LOG(c, "%s: communicationStepSize = %.17g s must be positive and finite", fn, H);
    return FMU_ERROR;
  }
  if (!(fabs(tc - st->dyn.time) <= tol)) {
    FMU_ERROR_LOG(c, "%s: currentCommunicationPoint = %.17g s is not the FMU's time %.17g s (the end of the previous "
                  "step, or the start time)", fn, tc, st->dyn.time);
    return FMU_ERROR;
  }
  t_end = tc + H;
  if (!on_grid(t_end)) {
    FMU_ERROR_LOG(c, "%s: t = %.17g s is past the sample grid", fn, t_end);
    return FMU_ERROR;
  }
  st->dyn.world.plant = &st->dyn.spec; /* a restored state's pointer may be another instance's */
  /* every actuation instant in [t_c, t_c + H): one period with the command held, then a reading */
  while ((st->dyn.k_next + 0.5) * PCVCC_PERIOD < t_end - tol) {
    if (pcvcc_world_advance(&st->dyn.world, st->set.omega, &c->sim) ||
        pcvcc_world_read(&st->dyn.world, reading, &seq, &age, &c->sim) || store_outputs(c, reading, seq, age)) {
      st->phase = FMU_ERROR_STATE;
      FMU_ERROR_LOG(c, "%s: the generated plant or sensor failed at t = %.17g s", fn,
                    (st->dyn.k_next + 0.5) * PCVCC_PERIOD);
      return FMU_ERROR;
    }
    st->dyn.k_next += 1.0;
  }
  st->dyn.time = t_end;
  result->reached = t_end;
  return FMU_OK;
}

/* ------------------------------------------------------------------------------------------
 * Variables */

static double *real_slot(fmu_state *st, const plant_variable *v, int i) {
  plant_settings *set = &st->set;
  switch (v->field) {
    case PF_F_TIME: return &st->dyn.time;
    case PF_F_OMEGA: return &set->omega[v->offset + i];
    case PF_F_Q0: return &set->q0[v->offset + i];
    case PF_F_JITTER: return &set->jitter;
    case PF_F_LAG: return &set->lag[v->offset + i];
    case PF_F_VEL_LIMIT: return &set->vel_limit[v->offset + i];
    case PF_F_ACCEL: return &set->accel[v->offset + i];
    case PF_F_SLIP: return &set->slip;
    case PF_F_ENC_RES: return &set->enc_res[v->offset + i];
    case PF_F_NOISE: return &set->noise[v->offset + i];
    case PF_F_Q: return &st->out.q[v->offset + i];
    case PF_F_V: return &st->out.v[v->offset + i];
    case PF_F_R: return &st->out.r[v->offset + i];
    case PF_F_Q_MEAS: return &st->out.q_meas[v->offset + i];
    default: return &st->out.age;
  }
}

static int *integer_slot(fmu_state *st, const plant_variable *v) {
  plant_settings *set = &st->set;
  switch (v->field) {
    case PF_F_AGE_MIN: return &set->age_min;
    case PF_F_AGE_MAX: return &set->age_max;
    case PF_F_AGE_KNOWN: return &set->age_known;
    case PF_F_DROPOUT_EVERY: return &set->dropout_every;
    case PF_F_DROPOUT_MIN: return &set->dropout_min;
    case PF_F_DROPOUT_MAX: return &set->dropout_max;
    case PF_F_SEED: return &set->seed;
    case PF_F_ODOMETRY: return &set->odometry;
    default: return &st->out.seq;
  }
}

/* 1 when every variable of vr[] exists, is of the type, may be set now (`setting`), and their
 * entries add up to n_values; 0 after logging otherwise. */
static int lookup(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr, size_t n_values,
                  int setting) {
  size_t i, total = 0;
  for (i = 0; i < nvr; ++i) {
    const plant_variable *v;
    if (vr[i] >= PCVCC_FMU_N_VARIABLES) {
      FMU_ERROR_LOG(c, "%s: no variable has value reference %u (0..%d)", fn, vr[i], PCVCC_FMU_N_VARIABLES - 1);
      return 0;
    }
    v = &plant_variables[vr[i]];
    if (!(types & (1u << v->type))) {
      FMU_ERROR_LOG(c, "%s: %s (value reference %u) is not of the call's type", fn, v->name, vr[i]);
      return 0;
    }
    if (setting && (v->access == FMU_A_OUTPUT || v->access == FMU_A_INDEPENDENT)) {
      FMU_ERROR_LOG(c, "%s: %s (value reference %u) is %s, not settable", fn, v->name, vr[i],
                    v->access == FMU_A_OUTPUT ? "an output" : "the independent variable");
      return 0;
    }
    if (setting && v->access == FMU_A_FIXED && !(c->st.phase & (FMU_INSTANTIATED | FMU_INITIALIZATION))) {
      FMU_ERROR_LOG(c, "%s: %s is a fixed parameter: set it before exiting initialization mode", fn, v->name);
      return 0;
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

/* In initialization mode the outputs are what the first reading will be (an importer may read them
 * there, FMI 2.0 InitialUnknowns); computed on a copy, for parameters that go together. */
static void preview(fmu_core *c) {
  fmu_state keep;
  if (c->st.phase != FMU_INITIALIZATION || settings_problem(&c->st.set)) return;
  keep = c->st;
  if (start_world(c) == 0) keep.out = c->st.out;
  keep.out.seq = 0; /* delivered when the run starts: a controller armed by a change of seq sees one */
  c->st = keep;
}

fmu_status fmu_get_reals(fmu_core *c, const char *fn, const unsigned int vr[], size_t nvr, double values[],
                         size_t n_values) {
  size_t i, at = 0;
  int j;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, 1u << FMU_T_REAL, vr, nvr, n_values, 0)) return FMU_ERROR;
  preview(c);
  for (i = 0; i < nvr; ++i)
    for (j = 0; j < plant_variables[vr[i]].count; ++j) values[at++] = *real_slot(&c->st, &plant_variables[vr[i]], j);
  return FMU_OK;
}

/* 1 when x is a value v may take (a parameter: finite and in its declared range; the command: finite). */
static int allowed(const plant_variable *v, double x) { return x >= v->min && x <= v->max; } /* NaN: 0 */

/* All values are checked before any is stored: a refused call changes nothing. */
fmu_status fmu_set_reals(fmu_core *c, const char *fn, const unsigned int vr[], size_t nvr, const double values[],
                         size_t n_values) {
  size_t i, at = 0;
  int j;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, 1u << FMU_T_REAL, vr, nvr, n_values, 1)) return FMU_ERROR;
  for (i = 0; i < nvr; ++i) {
    const plant_variable *v = &plant_variables[vr[i]];
    for (j = 0; j < v->count; ++j, ++at) {
      if (!allowed(v, values[at])) {
        FMU_ERROR_LOG(c, "%s: %s%s = %.17g is refused (%s); the previous value %.17g is kept", fn, v->name,
                      v->count > 1 ? " (an entry)" : "", values[at], v->allowed, *real_slot(&c->st, v, j));
        return FMU_ERROR;
      }
    }
  }
  for (i = 0, at = 0; i < nvr; ++i)
    for (j = 0; j < plant_variables[vr[i]].count; ++j, ++at) *real_slot(&c->st, &plant_variables[vr[i]], j) = values[at];
  return FMU_OK;
}

fmu_status fmu_get_integers(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr,
                            void *values, size_t n_values, fmu_store_fn store) {
  size_t i;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, types, vr, nvr, n_values, 0)) return FMU_ERROR;
  preview(c);
  for (i = 0; i < nvr; ++i) store(values, i, (long long)*integer_slot(&c->st, &plant_variables[vr[i]]));
  return FMU_OK;
}

fmu_status fmu_set_integers(fmu_core *c, const char *fn, unsigned types, const unsigned int vr[], size_t nvr,
                            const void *values, size_t n_values, fmu_load_fn load) {
  size_t i;
  if (fmu_null(c, fn, "vr[]", vr, nvr) || fmu_null(c, fn, "values[]", values, n_values)) return FMU_ERROR;
  if (!lookup(c, fn, types, vr, nvr, n_values, 1)) return FMU_ERROR;
  for (i = 0; i < nvr; ++i) {
    const plant_variable *v = &plant_variables[vr[i]];
    const long long x = load(values, i);
    if (!allowed(v, (double)x)) {
      FMU_ERROR_LOG(c, "%s: %s = %lld is refused (%s); the previous value %d is kept", fn, v->name, x, v->allowed,
                    *integer_slot(&c->st, v));
      return FMU_ERROR;
    }
  }
  for (i = 0; i < nvr; ++i) *integer_slot(&c->st, &plant_variables[vr[i]]) = (int)load(values, i);
  return FMU_OK;
}

/* ------------------------------------------------------------------------------------------
 * FMU states */

static int whole(double x) { return isfinite(x) && floor(x) == x; }

const char *fmu_state_problem(fmu_core *c, const fmu_state *st, char *why, size_t size) {
  const unsigned phase = (unsigned)st->phase;
  const pcvcc_world *w = &st->dyn.world;
  int i;
  UNUSED(c);
  if (!(phase & FMU_ANY_PHASE) || (phase & (phase - 1u)) != 0) return "its phase is none of the FMU's";
  for (i = 0; i < PCVCC_FMU_N_VARIABLES; ++i) {
    const plant_variable *v = &plant_variables[i];
    int j;
    if (v->access != FMU_A_FIXED && v->access != FMU_A_INPUT) continue;
    for (j = 0; j < v->count; ++j) {
      const double x = v->type == FMU_T_REAL ? *real_slot((fmu_state *)st, v, j)
                                             : (double)*integer_slot((fmu_state *)st, v);
      if (!allowed(v, x)) {
        snprintf(why, size, "its %s is out of its range (%s)", v->name, v->allowed);
        return why;
      }
    }
  }
  if (settings_problem(&st->set)) return "its parameters do not go together";
  if (!on_grid(st->dyn.time)) return "its time is not finite or is past the sample grid";
  if (!whole(st->dyn.k_next) || st->dyn.k_next != first_instant(st->dyn.time))
    return "its next actuation instant does not follow its time";
  if (st->dyn.ended != 0) return "its end flag is set (the plant never ends a run)";
  if (w->taken < 0 || w->periods < 0 || w->last_number < 0 || w->last_number > w->taken || w->dropout_left < 0 ||
      w->dropout_left > PCVCC_FMU_INT_MAX)
    return "its sensor counters are not ones a run reaches";
  return NULL;
}
