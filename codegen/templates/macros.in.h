{#- Macros shared by the headers' templates (interface.in.h, simulation.in.h); renders no file. -#}
{% macro ports(resolved, keys) %}
{% for key in keys %}
{% set role = resolved.roles[key] %}
{% set R = "PCVCC_" ~ key.upper() ~ "_" %}
/* {{ key }}: {{ role.functions.values() | join(", ") }} */
#define {{ R }}N_IN {{ role.inputs | length }}
#define {{ R }}N_OUT {{ role.outputs | length }}
{% for kind, list in (("IN", role.inputs), ("OUT", role.outputs)) %}
{% for port in list %}
#define {{ R }}{{ kind }}_{{ port.name.upper() }} {{ loop.index0 }}
#define {{ R }}{{ kind }}_{{ port.name.upper() }}_SIZE {{ port.size }}
{% endfor %}
{% endfor %}
{% endfor %}
{% endmacro %}

{% macro work(resolved, keys, prefix) %}
{% for fname in resolved.function_names(keys) %}
{% set fn = resolved.functions[fname] %}
/* {{ fname }}: {{ fn.n_operations }} operations */
#define PCVCC_{{ fname.upper() }}_SZ_ARG {{ fn.sz_arg }}
#define PCVCC_{{ fname.upper() }}_SZ_RES {{ fn.sz_res }}
#define PCVCC_{{ fname.upper() }}_SZ_IW {{ fn.sz_iw }}
#define PCVCC_{{ fname.upper() }}_SZ_W {{ fn.sz_w }}
{% endfor %}
/* The largest, and at least 1 so that each can size a C array */
{% for sz in ("sz_arg", "sz_res", "sz_iw", "sz_w") %}
#define {{ prefix }}MAX_{{ sz.upper() }} {{ resolved.largest_work(keys, sz) }}
{% endfor %}
{% endmacro %}

{% macro field_table(kind, fields, ranges) %}
/* The {{ kind }} vector's fields, for messages: name, offset, size, unit{{ ", the allowed range in words */" if ranges else " */" }}
#define PCVCC_N_{{ kind.upper() }}_FIELDS {{ fields | length }}
static const pcvcc_field pcvcc_{{ kind }}_fields[PCVCC_N_{{ kind.upper() }}_FIELDS] = {
{% for f in fields %}
  {{ "{" }}{{ f.name | c_string }}, {{ f.offset }}, {{ f.size }}, {{ f.unit | c_string }}, {{ (f.range | c_string) if ranges else '""' }}},
{% endfor %}
};
{% endmacro %}

{% macro struct(name, ports, comment) %}
/* {{ comment }} */
typedef struct {
{% for p in ports %}
  {{ (("casadi_real %s;" | format(p.name)) if p.size == 1 else ("casadi_real %s[%d];" | format(p.name, p.size))) | ljust(34) }} /* {{ p.size }}: {{ p.description | c_comment }} */
{% endfor %}
} {{ name }};
{% endmacro %}
