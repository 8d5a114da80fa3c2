{#- <name>_interface.h (through pcvcc_model.h): the controller's interface for firmware, from the
    typed contract `resolved` (codegen/contract.py); `first_line` is the do-not-edit banner. -#}
{% import "macros.in.h" as m %}
{% set name = resolved.model.name %}
{% set gen = resolved.generator %}
{% set model = resolved.model %}
{% filter aligned(56) %}
/* {{ first_line }} */
/* {{ name }}_interface.h: the controller of model '{{ name }}' for firmware: dimensions, period, parameter
 * layout and ranges, the step's ports, memory, fault bits, work sizes (rendered from
 * {{ name }}_resolved.json). It names no task, path, plant or log (those are {{ name }}_simulation.h's). */
#ifndef PCVCC_INTERFACE_H
#define PCVCC_INTERFACE_H

#include "{{ name }}_controller.h"

/* Provenance */
#define PCVCC_MODEL_NAME {{ name | c_string }}
#define PCVCC_VERSION {{ gen.pcvcc | c_string }}
#define PCVCC_CASADI_VERSION {{ gen.casadi | c_string }}
#define PCVCC_PINOCCHIO_VERSION {{ gen.pinocchio | c_string }}
#define PCVCC_SINGLE_PRECISION {{ 1 if gen.single else 0 }} /* casadi_real is float (1) or double (0) */

/* Dimensions */
#define PCVCC_M {{ model.m }} /* joints per arm */
#define PCVCC_NQ {{ model.nq }} /* configuration q = (x_sp, y_sp, mu, phi_l, phi_r, theta_l, theta_r) */
#define PCVCC_N_OMEGA {{ model.n_omega }} /* controlled velocities (phi_l', phi_r', theta_l', theta_r') */
#define PCVCC_NP {{ model.np }} /* controller parameter vector p */
#define PCVCC_MEM_SIZE {{ resolved.memory | sum(attribute="size") }} /* the step's memory besides s (pcvcc/controller/memory.py) */
#define PCVCC_WHEEL_RADIUS {{ resolved.platform.r_w | c_double }} /* drive-wheel radius r_w [m] */
#define PCVCC_HALF_AXLE {{ resolved.platform.a | c_double }} /* half axle length a [m] */

/* Timing: the steps are generated for this period */
#define PCVCC_RATE_HZ {{ model.rate_hz | c_double }} /* control rate [Hz] */
#define PCVCC_PERIOD {{ model.period_s | c_double }} /* control period h = 1 / rate [s] */

/* Parameter layout: offset into p and size of each field */
{% for field in resolved.parameters %}
#define PCVCC_P_{{ field.name.upper() }} {{ field.offset }} /* {{ ("[%s] %s: %s" | format(field.unit, field.range, field.description)) | c_comment }} */
#define PCVCC_P_{{ field.name.upper() }}_SIZE {{ field.size }}
{% endfor %}
#define PCVCC_P_CTL {{ resolved.controller_block.offset }} /* what the law is told: the block a plant scenario replaces */
#define PCVCC_P_CTL_SIZE {{ resolved.controller_block.size }}

typedef struct { const char *name; int offset, size; const char *unit, *range; } pcvcc_field;
{{ m.field_table("param", resolved.parameters, true) }}
{{ m.field_table("memory", resolved.memory, false) }}
{% if resolved.fixed_geometry %}
/* The fixed-geometry build: its steps compute with these entries of p as constants (the robot's
 * limits, servo model and sensor figures: pcvcc/controller/robot_entries.py) whatever p holds, so
 * its parameter check refuses a p whose entries differ. Each: its index in p, the build's value. */
#define PCVCC_FIXED_GEOMETRY 1
#define PCVCC_N_FIXED_ENTRIES {{ resolved.fixed_geometry.entries | length }}
typedef struct { int index; const char *value; } pcvcc_fixed_entry;
static const pcvcc_fixed_entry pcvcc_fixed_entries[PCVCC_N_FIXED_ENTRIES] = {
{% for e in resolved.fixed_geometry.entries %}
  {{ "{" }}{{ e.index }}, {{ e.words | c_string }}}, /* {{ e.label }} */
{% endfor %}
};
{% endif %}
/* The config's parameters and start pose (its task {{ task.name }}'s): a firmware's starting point */
static const casadi_real pcvcc_default_params[PCVCC_NP] = {
{{ task.params["pcvcc"] | map("c_real", gen.single) | wrap("  ") }}
};
static const casadi_real pcvcc_default_q[PCVCC_NQ] = {
{{ task.q0 | map("c_real", gen.single) | wrap("  ") }}
};

/* Ports: each function's input and output indices and sizes. The controller's functions read and
 * write every port: a caller connects them all (pcvcc_step_ports does), no NULL. */
{% set ins = resolved.step_ports.inputs %}
{% set outs = resolved.step_ports.outputs %}
{{ m.ports(resolved, resolved.firmware_roles) }}
{{ m.struct("pcvcc_step_in", ins | rejectattr("memory") | rejectattr("name", "eq", "p"),
            "What one controller step is given besides its parameters and memory") }}
{{ m.struct("pcvcc_memory", ins | selectattr("memory"),
            "The controller's memory from one period to the next: zeros at the start") }}
{{ m.struct("pcvcc_step_out", outs | rejectattr("memory"), "What one controller step returns besides the next memory") }}
/* A step call's inputs and outputs wired to the structs (arg and res of CasADi's calling
 * convention); `next` receives the memory after the step. */
static inline void pcvcc_step_ports(const pcvcc_step_in *in, const casadi_real *p, const pcvcc_memory *mem,
                                    pcvcc_memory *next, pcvcc_step_out *out, const casadi_real **arg,
                                    casadi_real **res) {
{% for p in ins %}
  arg[PCVCC_STEP_IN_{{ p.name.upper() }}] = {{ "p" if p.name == "p" else ("&" if p.size == 1 else "") ~ ("mem->" if p.memory else "in->") ~ p.name }};
{% endfor %}
{% for p in outs %}
  res[PCVCC_STEP_OUT_{{ p.name.upper() }}] = {{ "&" if p.size == 1 else "" }}{{ ("next->" ~ p.name[:-5]) if p.memory else ("out->" ~ p.name) }};
{% endfor %}
}

/* Fault bits of the step's `fault` output (pcvcc/controller/faults.py) */
{% set by_bit = resolved.faults.by_bit() %}
{% for key, bit in by_bit %}
#define PCVCC_FAULT_{{ key.upper() }} {{ bit }}
{% endfor %}
#define PCVCC_FAULT_STOPPING {{ resolved.faults.stopping }} /* bits that stop the robot (omega = 0) */
#define PCVCC_FAULT_LATCHED {{ resolved.faults.latched }} /* bits that latch: the robot stays stopped */
#define PCVCC_N_FAULTS {{ by_bit | length }}
/* Each fault bit in words, for messages, in bit order */
typedef struct { int bit; const char *words; } pcvcc_fault_name;
static const pcvcc_fault_name pcvcc_fault_names[PCVCC_N_FAULTS] = {
{% for key, bit in by_bit %}
  {PCVCC_FAULT_{{ key.upper() }}, {{ resolved.faults.words[key] | c_string }}},
{% endfor %}
};

/* Work per call (CasADi sz_arg, sz_res, sz_iw, sz_w): callers pass arrays this large */
{{ m.work(resolved, resolved.firmware_roles, "PCVCC_") }}
/* The controller steps, by solver */
{% for s in resolved.solvers %}
#define PCVCC_SOLVER_{{ s.upper() }} {{ loop.index0 }}
{% endfor %}
#define PCVCC_N_SOLVERS {{ resolved.solvers | length }}
typedef int (*pcvcc_function)(const casadi_real **arg, casadi_real **res, casadi_int *iw, casadi_real *w,
                              int mem);
static const char *const pcvcc_solver_names[PCVCC_N_SOLVERS] = {{ "{" }}{{ resolved.solvers | map("c_string") | join(", ") }}};
static const pcvcc_function pcvcc_step_functions[PCVCC_N_SOLVERS] = {{ "{" }}{{ resolved.solvers | map("extract", resolved.roles.step.functions) | join(", ") }}};
#define pcvcc_check_params {{ resolved.roles.check_params.functions.check_params }}
#define pcvcc_check_memory {{ resolved.roles.check_memory.functions.check_memory }}

#endif /* PCVCC_INTERFACE_H */
{% endfilter %}
