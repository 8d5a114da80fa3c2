{#- pcvcc_model.h and pcvcc_sim.h: the folder's model under one fixed name, so that the hand-written
    runtime compiles against any model without a -D flag (an FMU's sources/ are rebuilt by tools
    that pass none). `fixed` is the file's name, `target` the model's header it includes. -#}
/* {{ first_line }} */
/* {{ fixed }}: model '{{ resolved.model.name }}' for the hand-written C of firmware_sim/: {{ what }}. */
#ifndef {{ guard }}
#define {{ guard }}

#include "{{ target }}"

#endif /* {{ guard }} */
