/* pcvcc_tasks.h: the simulation side of the hand-written runtime: the tasks, plants and schemes
 * of the generated tables by name, a task's desired path at a time, and a log row. For the
 * programs that close the loop without a robot (the harness, the FMU core, the emulator's closed
 * loop); a firmware needs none of it. The simulated world itself is pcvcc_world.h's. Includes the generated pcvcc_sim.h (and through it the
 * firmware interface) and the runtime. */
#ifndef PCVCC_TASKS_H
#define PCVCC_TASKS_H

#include "pcvcc_runtime.h"
#include "pcvcc_sim.h"

/* Work memory of one generated call of the simulation's functions or the controller's. */
typedef struct {
  const casadi_real *arg[PCVCC_SIM_MAX_SZ_ARG > PCVCC_MAX_SZ_ARG ? PCVCC_SIM_MAX_SZ_ARG : PCVCC_MAX_SZ_ARG];
  casadi_real *res[PCVCC_SIM_MAX_SZ_RES > PCVCC_MAX_SZ_RES ? PCVCC_SIM_MAX_SZ_RES : PCVCC_MAX_SZ_RES];
  casadi_int iw[PCVCC_SIM_MAX_SZ_IW > PCVCC_MAX_SZ_IW ? PCVCC_SIM_MAX_SZ_IW : PCVCC_MAX_SZ_IW];
  casadi_real w[PCVCC_SIM_MAX_SZ_W > PCVCC_MAX_SZ_W ? PCVCC_SIM_MAX_SZ_W : PCVCC_MAX_SZ_W];
} pcvcc_sim_work;

/* Every port of a simulation call unconnected. */
void pcvcc_sim_clear_ports(pcvcc_sim_work *work);

/* The task, scheme index or plant of that name; NULL (-1) for none. */
const pcvcc_task *pcvcc_find_task(const char *name);
int pcvcc_find_scheme(const char *name);
const pcvcc_plant_spec *pcvcc_find_plant(const char *name);

/* A desired path at time t: r_p (6) [m], r_p' (6) [m/s] and r_p'' (6) [m/s^2]. Returns 0 or the
 * function's status. */
int pcvcc_path_at(pcvcc_function path, casadi_real t, casadi_real *r_p, casadi_real *dr_p, casadi_real *ddr_p,
                  pcvcc_sim_work *work);

#endif /* PCVCC_TASKS_H */
