{#- pcvcc_fmu_config.h: the FMU wrapper's data (codegen/fmu_header.py): `variables` the layout's
    rows (variable, (has_range, min, max, allowed in words)), `groups` the first variable and the
    entries of each wrapper field, `fl` the layout module (codegen/fmu_layout.py). -#}
{% filter aligned(48) %}
/* {{ resolved.generated }} */
/* pcvcc_fmu_config.h: the FMI {{ fmi }}.0 FMU's variables, GUID, log categories and enumeration values for
 * the wrapper (firmware_sim/fmu/pcvcc_fmu.c), rendered with modelDescription.xml from
 * {{ resolved.model.name }}_resolved.json. Data only; it is included through pcvcc_fmu.h. */
#ifndef PCVCC_FMU_CONFIG_H
#define PCVCC_FMU_CONFIG_H

#include {{ "pcvcc_sim.h" | c_string }}

#define PCVCC_FMU_FMI_VERSION {{ fmi }}
#define PCVCC_FMU_MODEL_IDENTIFIER {{ identifier | c_string }}
#define PCVCC_FMU_GUID {{ guid | c_string }} /* FMI 3.0: the instantiation token */
#define PCVCC_FMU_DEFAULT_TASK {{ task_index }} /* 1-based: {{ task.name | c_comment }}, whose values are the starts */
#define PCVCC_FMU_TASK_START {{ fl.task_start(resolved) }} /* the parameter task's start value */
#define PCVCC_FMU_SCHEME_PCVCC {{ resolved.schemes.index("pcvcc") }} /* the task table's parameter vector the starts are */
#define PCVCC_FMU_STEP_TRACKING {{ resolved.solvers.index("tracking") }} /* index into the steps */
#define PCVCC_FMU_STEP_ADJUST {{ resolved.solvers.index("adjust") }}
#define PCVCC_FMU_SOLVER_TRACKING {{ item("Solver", "tracking") }} /* values of the solver parameter */
#define PCVCC_FMU_SOLVER_ADJUST {{ item("Solver", "adjust") }}
#define PCVCC_FMU_ON_FAULT_END {{ item("OnFault", "end") }} /* the on_fault parameter's value for end */
#define PCVCC_FMU_OUTPUT_HOLD_STEP {{ item("OutputHold", "step") }} /* the output_hold parameter's value for step */
#define PCVCC_FMU_OUTPUT_HOLD_POINT {{ item("OutputHold", "point") }} /* the output_hold parameter's value for point */
#define PCVCC_FMU_TIME_TOLERANCE {{ fl.TIME_TOLERANCE | c_double }} /* a sample instant this close to a communication point is at it [periods] */
#define PCVCC_FMU_GRID_PERIODS {{ fl.GRID_PERIODS | c_double }} /* the period grid is exact up to this many periods */

/* Log categories of modelDescription.xml, in its order, and the ones loggingOn enables */
#define PCVCC_FMU_N_CATEGORIES {{ fl.LOG_CATEGORIES | length }}
{% for key, _, _ in fl.LOG_CATEGORIES %}
#define PCVCC_FMU_CAT_{{ key }} {{ loop.index0 }}
{% endfor %}
#define PCVCC_FMU_CATEGORIES_LOGGING_ON ({{ logging_on | map("format_mask") | join(" | ") }}) /* what instantiation with loggingOn enables (without: none) */
static const char *const pcvcc_fmu_categories[PCVCC_FMU_N_CATEGORIES] = {
{% for _, cat, _ in fl.LOG_CATEGORIES %}
  {{ cat | c_string }},
{% endfor %}
};

/* The first value reference and the entries of each of the wrapper's fields (p: its first parameter) */
{% for target, group in groups.items() %}
#define PCVCC_FMU_VR_{{ target }} {{ group[0].vr }} /* {{ group[0].name | c_comment }} */
#define PCVCC_FMU_N_{{ target }} {{ group | sum(attribute="count") }} /* entries */
{% endfor %}

/* The variables by value reference: X(name, type, field, offset, count, access, has_range, min, max,
 * allowed values in words) */
#define PCVCC_FMU_N_VARIABLES {{ variables | length }}
#define PCVCC_FMU_VARIABLES(X) \
{% for v, (has, lo, hi, allowed) in variables %}
  X({{ v.name | c_string }}, {{ v.type.upper() }}, {{ v.target }}, {{ v.offset }}, {{ v.count }}, {{ v.access }}, {{ has }}, {{ lo }}, {{ hi }}, {{ allowed | c_string }}) \
{% endfor %}

#endif /* PCVCC_FMU_CONFIG_H */
{% endfilter %}
