{#- <name>_simulation.h (through pcvcc_sim.h): the simulated world around the controller, from the
    typed contract `resolved` (codegen/contract.py); `first_line` is the do-not-edit banner. -#}
{% import "macros.in.h" as m %}
{% set name = resolved.model.name %}
{% set roles = resolved.roles %}
{% set schemes = resolved.schemes %}
{% filter aligned(56) %}
/* {{ first_line }} */
/* {{ name }}_simulation.h: the simulated world around the controller of model '{{ name }}': its plant,
 * sensor, measurement, log row and paths, the task and plant tables and the log layout (rendered
 * from {{ name }}_resolved.json). The harness, the FMU core and the emulator's closed loop include it. */
#ifndef PCVCC_SIMULATION_H
#define PCVCC_SIMULATION_H

#include "{{ model_header }}"
{% for h in resolved.simulation_headers %}
#include "{{ h }}"
{% endfor %}

#define PCVCC_PLANT_SUBSTEPS {{ resolved.model.plant_substeps }} /* RK4 steps per period in the plant step */

/* Ports of the simulation's functions */
{{ m.ports(resolved, resolved.simulation_roles) }}
/* Work per call of the simulation's functions */
{{ m.work(resolved, resolved.simulation_roles, "PCVCC_SIM_") }}
{% set columns = resolved.log.columns %}
/* Log: one row per control instant, these columns (the row: the generated pcvcc_log_row) */
#define PCVCC_LOG_N_COLUMNS {{ columns | length }}
#define PCVCC_LOG_HEADER \
{% for chunk in columns | batch(8) %}
  {{ (chunk | join(",") ~ ("" if loop.last else ",")) | c_string }}{{ "" if loop.last else " \\" }}
{% endfor %}
#define pcvcc_log_row {{ roles.log.functions.log }}

/* Tasks */
#define PCVCC_N_TASKS {{ resolved.tasks | length }}
#define PCVCC_N_SCHEMES {{ schemes | length }}
#define PCVCC_MAX_STEPS {{ resolved.tasks | map(attribute="steps") | max }} /* longest task, in periods */
{% for s in schemes %}
#define PCVCC_SCHEME_{{ s | c_name }} {{ loop.index0 }}
{% endfor %}

typedef struct {
  const char *name;
  int solver;                    /* PCVCC_SOLVER_* */
  double duration;               /* [s] */
  long steps;                    /* periods in duration: round(duration / h) */
  double q0[PCVCC_NQ];           /* nq: initial configuration */
  double r0[6];                  /* 6: both hands' start points r(q0), where the path starts [m] */
  double p[PCVCC_N_SCHEMES][PCVCC_NP]; /* schemes x np: parameter vector per scheme */
  pcvcc_function path;           /* r_p(t), r_p'(t), r_p''(t) of this task */
  const char *path_name;
} pcvcc_task;

static const char *const pcvcc_scheme_names[PCVCC_N_SCHEMES] = {{ "{" }}{{ schemes | map("c_string") | join(", ") }}};

static const pcvcc_task pcvcc_tasks[PCVCC_N_TASKS] = {
{% for t in resolved.tasks %}
  { /* {{ t.description | c_comment }} */
    {{ t.name | c_string }}, PCVCC_SOLVER_{{ t.solver.upper() }}, {{ t.duration | c_double }}, {{ t.steps }},
    { /* q0 */
{{ t.q0 | map("c_double") | wrap("      ") }}
    },
    { /* r0 */
{{ t.r0 | map("c_double") | wrap("      ") }}
    },
    {
{% for s in schemes %}
      { /* p, {{ s }} */
{{ t.params[s] | map("c_double") | wrap("        ") }}
      },
{% endfor %}
    },
    {{ t.path_function }}, {{ t.path_function | c_string }},
  },
{% endfor %}
};

{% set plants = resolved.plants %}
/* Plants: the config's plant table, for the harness's simulated world (firmware_sim/world/pcvcc_world.c).
 * w is each plant's data vector (pcvcc/tasks/world.py), ctl what the law is told: it replaces the
 * block of p at PCVCC_P_CTL. */
#define PCVCC_N_PLANTS {{ plants | length }}
#define PCVCC_MAX_PLANT_DELAY {{ plants | map(attribute="age_max") | max }} /* oldest reading delivered [periods] */
#define PCVCC_N_W {{ resolved.world | sum(attribute="size") }} /* a plant's data vector w */
{% for f in resolved.world %}
#define PCVCC_W_{{ f.name.upper() }} {{ f.offset }} /* {{ ("[%s] %s" | format(f.unit, f.description)) | c_comment }} */
#define PCVCC_W_{{ f.name.upper() }}_SIZE {{ f.size }}
{% endfor %}

typedef struct {
  const char *name;
  const char *description;
  int age_min, age_max;          /* each reading is a..b periods old (uniform; a = b: a fixed delay) */
  int age_known;                 /* 1: the step is given each reading's age (else -1) */
  int dropout_every;             /* readings go missing about every this many periods (0: never) ... */
  int dropout_min, dropout_max;  /* ... for a..b periods */
  double jitter;                 /* each period's true duration is uniform in (1 +- this) h */
  unsigned long long seed;       /* of the random generator (pcvcc/tasks/noise.py) */
  double w[PCVCC_N_W];           /* the plant's data */
  double ctl[PCVCC_P_CTL_SIZE];  /* what the law is told: p's block at PCVCC_P_CTL */
} pcvcc_plant_spec;

static const pcvcc_plant_spec pcvcc_plants[PCVCC_N_PLANTS] = {
{% for pl in plants %}
  { {{ pl.name | c_string }}, {{ pl.description | c_string }}, {{ pl.age_min }}, {{ pl.age_max }}, {{ pl.age_known }}, {{ pl.dropout_every }}, {{ pl.dropout_min }}, {{ pl.dropout_max }}, {{ pl.jitter | c_double }}, {{ pl.seed }}ULL,
    { /* w */
{{ pl.world | map("c_double") | wrap("      ") }}
    },
    { /* ctl */
{{ pl.controller | map("c_double") | wrap("      ") }}
    },
  },
{% endfor %}
};
{% for key in ("plant", "sense", "measure") %}
#define pcvcc_{{ key }} {{ roles[key].functions.values() | first }}
{% endfor %}

#endif /* PCVCC_SIMULATION_H */
{% endfilter %}
