/* mcu_world.h: the simulated robot of a closed loop on the target, in double precision whatever
 * the controller's: the plant, the measurement and the true desired path of the double model.
 * Plain doubles, no model types, so that a program built against a float model can use it (the
 * world is linked as one object whose only global symbols are these; pcvcc/codegen/cross.py). */
#ifndef MCU_WORLD_H
#define MCU_WORLD_H

/* The task's initial configuration into q0 (room for nq_max entries). Returns nq, or -1 for an
 * unknown task or too small a buffer. */
int mcu_world_start(const char *task, double *q0, int nq_max);

/* r (6) [m] and s_l (3) [m] at q. Returns 0 or the generated function's status. */
int mcu_world_measure(const double *q, double *r, double *s_l);

/* q_next: q after omega [rad/s] is held for one period. Returns 0 or the function's status. */
int mcu_world_advance(const double *q, const double *omega, double *q_next);

/* The task's true path at t [s]: r_p (6) [m], dr_p (6) [m/s]. Returns 0, -1 for an unknown task,
 * or the function's status. */
int mcu_world_path(const char *task, double t, double *r_p, double *dr_p);

#endif /* MCU_WORLD_H */
