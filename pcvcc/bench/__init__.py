"""`pcvcc bench`: what the generated step costs, against the alternatives, on the same states.

Measurement only, no assertions: every number comes with the states it was taken on and a check
of each alternative's answer, so that a fast but wrong solver is reported as wrong, not timed.

Modules: `states` (the seeded states along ok-straight), `timing` (statistics), `qp` (Eq. 12
per state and its reference solution), `qp_solvers` (the QP solvers, each optional), `c_step` (the
generated step and code-generated qrqp timed in C), `pink_ik` (pink on the two arms), `tasks`
(whole closed-loop tasks), `report` (the table and the JSON), `run` (all of it in one run).
"""
