"""Each generated function, compiled, against the CasADi Function it came from (1e-12, relative
where values exceed 1) at 1000 seeded inputs in realistic ranges; the plant and the measurement
also against the Python world's numpy formulas (servos, sensors) and Pinocchio's numeric
kinematics."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pcvcc.codegen import functions
from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import ParamLayout, task_parameters
from pcvcc.model.urdf import inspect_arm
from pcvcc.tasks import world
from pcvcc.tasks.plant import Plant
from pcvcc.tasks.schemes import SCHEMES

N_SAMPLES = 1000
TOL = 1e-12
SEED = 20240604

NAMES = ["sim_step_tracking", "sim_step_adjust", "sim_check_params", "sim_check_memory", "sim_plant_step", "sim_sense",
         "sim_measure", "sim_log_row", "sim_path_ok_straight", "sim_path_ok_spin", "sim_path_adjust",
         "sim_path_adjust_rho0", "sim_path_hexagon", "sim_path_soak"]


@pytest.fixture(scope="module")
def roles(config):
    return functions.model_roles(config)


@pytest.fixture(scope="module")
def library(c_model):
    return load_library(c_model.build.library)


class Sampler:
    """Inputs by port name, in the ranges the controller meets: q inside the joint limits, r_p
    near r(q), parameters of the shipped tasks with gains and targets perturbed."""

    def __init__(self, config, robot, rng: np.random.Generator):
        self.config, self.robot, self.rng = config, robot, rng
        infos = [inspect_arm(arm) for arm in (config.left, config.right)]
        self.lower = np.concatenate([i.lower for i in infos])
        self.upper = np.concatenate([i.upper for i in infos])
        self.layout = ParamLayout.for_arms(config.m)

    def q(self, n: int) -> np.ndarray:
        rng = self.rng
        base = np.c_[rng.uniform(-3, 3, (n, 2)), rng.uniform(-np.pi, np.pi, n), rng.uniform(-100, 100, (n, 2))]
        return np.c_[base, rng.uniform(self.lower, self.upper, (n, self.lower.size))]

    def p(self, n: int) -> np.ndarray:
        rng, L = self.rng, self.layout
        tasks, plants = list(self.config.tasks.values()), list(self.config.plants.values())
        out = np.empty((n, L.size))
        for k in range(n):
            p = task_parameters(self.config, tasks[rng.integers(len(tasks))], scheme=SCHEMES[rng.integers(2)],
                                settings=plants[rng.integers(len(plants))].controller)
            for name in ("zeta", "sigma", "alpha", "lambda1", "lambda2", "lambda3", "b"):
                p[L.field(name).offset] *= np.exp(rng.uniform(-0.7, 0.7))
            for name, spread in (("rho", 2.0), ("x_p", 0.5), ("y_p", 0.5), ("theta_lp", 0.3), ("theta_rp", 0.3)):
                f = L.field(name)
                p[f.offset:f.offset + f.size] += rng.uniform(-spread, spread, f.size)
            out[k] = p
        return out

    def memory(self, q: np.ndarray) -> np.ndarray:
        """Memories the step meets: counters, scores and latches, commands in their bounds, estimates
        near the measured q."""
        rng, n = self.rng, len(q)
        layout = memory_layout(self.config.m, self.config.max_delay_periods)
        c, nq = self.config, q.shape[1]
        hist = layout.field("q_moved").size // nq
        drawn = dict(readings=rng.integers(0, 300, n), last_seq=rng.integers(0, 3, n), stale=rng.integers(0, 15, n),
                     t_prev=rng.uniform(-0.5, 10.5, n), bias=rng.normal(0, 1e-3, (n, nq)),
                     v_est=rng.uniform(c.omega_min, c.omega_max, (n, c.n_omega)),
                     q_est=q + rng.normal(0, 1e-3, q.shape),
                     q_moved=rng.normal(0, 1e-3, (n, nq * hist)),
                     u_prev=rng.uniform(c.omega_min, c.omega_max, (n, c.n_omega)), ramping=rng.integers(0, 3, n),
                     v_ff=rng.uniform(c.omega_min, c.omega_max, (n, c.n_omega)),
                     lost=rng.integers(0, 300, n), osc=rng.uniform(0, 0.1, (n, c.n_omega)),
                     osc_dir=rng.integers(-1, 2, (n, c.n_omega)), innov=rng.uniform(0, 50, n),
                     lost_latched=rng.integers(0, 2, n) * (rng.uniform(size=n) < 0.1),
                     osc_latched=rng.integers(0, 2, n) * (rng.uniform(size=n) < 0.1),
                     innov_latched=rng.integers(0, 2, n) * (rng.uniform(size=n) < 0.1),
                     mis_taken=rng.uniform(c.omega_min, c.omega_max, (n, c.n_omega)),
                     step_wheels=rng.uniform(0, 1.5, n), step_joints=rng.uniform(0, 1.5, n),
                     mis_innov=rng.normal(0, 1e-4, (n, c.n_omega)), mis_phi=rng.normal(0, 0.1, (n, c.n_omega)),
                     mis_latched=rng.integers(0, 2, n) * (rng.uniform(size=n) < 0.1))
        return np.array([layout.pack({k: v[i] for k, v in drawn.items()}) for i in range(n)])

    def inputs(self, f, n: int) -> list[np.ndarray]:
        """One (n, size) array per input of f."""
        rng = self.rng
        drawn: dict[str, np.ndarray] = {}
        for i, name in enumerate(f.name_in()):
            size = f.size1_in(i)
            if name == "t":
                drawn[name] = rng.uniform(-0.5, 10.5, (n, 1))       # paths clip outside [0, T]
            elif name == "q":
                drawn[name] = self.q(n)
            elif name == "s":
                drawn[name] = rng.uniform(-0.5, 0.5, (n, size))
            elif name == "r_p":
                r = np.asarray(self.robot.r.map(n)(drawn["q"].T)).T
                drawn[name] = r + rng.normal(0, 0.01, (n, size))
            elif name in ("dr_p", "ddr_p"):
                drawn[name] = rng.uniform(-0.5, 0.5, (n, size))
            elif name == "age":
                # unknown (the configured delay), or told: fresh, one or two periods old, too old
                drawn[name] = rng.choice([-1.0, 0.0, 1.0, 2.0, 5.0], (n, 1))
            elif name in ("active", "sl", "r"):
                drawn[name] = rng.uniform(-1, 1, (n, size))
            elif name == "fault":
                drawn[name] = rng.integers(0, 256, (n, 1)).astype(float)
            elif name == "p":
                drawn[name] = self.p(n)
            elif name == "omega":
                drawn[name] = rng.uniform(self.config.omega_min, self.config.omega_max, (n, size))
            elif name == "seq":
                # fresh about half the time, repeated (stale counting) the other half
                drawn[name] = rng.integers(0, 3, (n, 1)).astype(float)
            elif name == "hold":
                drawn[name] = rng.choice([1.0, 1.0, 1.0, 2.0, 10.0], (n, 1))
            elif name == "mem":
                drawn[name] = self.memory(drawn.get("q", self.q(n)))
            elif name in ("v", "u"):
                drawn[name] = rng.uniform(self.config.omega_min, self.config.omega_max, (n, size))
            elif name == "w":
                plants = list(self.config.plants.values())
                drawn[name] = np.array([world.world_parameters(self.config, plants[rng.integers(len(plants))])
                                        for _ in range(n)])
            elif name == "h":   # the plant's period: the config's, jittered
                drawn[name] = self.config.period * rng.uniform(0.7, 1.3, (n, 1))
            elif name == "z":
                drawn[name] = rng.normal(0, 1, (n, size))
            elif name == "odo":
                drawn[name] = drawn["q"][:, 0:3] + rng.normal(0, 0.01, (n, 3))
            elif name == "phi_prev":
                drawn[name] = drawn["q"][:, 3:5] + rng.normal(0, 0.01, (n, 2))
            else:
                raise AssertionError(f"{f.name()}: no sampler for input {name!r}; add one")
        return [drawn[name] for name in f.name_in()]


def _function(roles, name):
    return next(f for role in roles.values() for f in role.functions.values() if f.name() == name)


def test_every_generated_function_is_covered(roles):
    assert sorted(f.name() for role in roles.values() for f in role.functions.values()) == sorted(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_compiled_function_equals_its_casadi_function(name, config, robot, roles, library):
    f = _function(roles, name)
    compiled = CompiledFunction(library, name)
    assert compiled.sizes_in == [f.numel_in(i) for i in range(f.n_in())]
    assert compiled.sizes_out == [f.numel_out(i) for i in range(f.n_out())]
    rng = np.random.default_rng([SEED, NAMES.index(name)])
    ins = Sampler(config, robot, rng).inputs(f, N_SAMPLES)
    ref = [np.asarray(v) for v in f.map(N_SAMPLES).call([ca.DM(a.T) for a in ins])]
    got = [np.empty((N_SAMPLES, n)) for n in compiled.sizes_out]
    for k in range(N_SAMPLES):
        for j, v in enumerate(compiled(*[a[k] for a in ins])):
            got[j][k] = v
    for j, out_name in enumerate(f.name_out()):
        want = ref[j].T.reshape(N_SAMPLES, -1)
        err = np.abs(got[j] - want) / np.maximum(1.0, np.abs(want))
        worst = np.unravel_index(np.argmax(err), err.shape)
        assert err.max() <= TOL, (f"{name}.{out_name}: relative error {err.max():.2e} at sample {worst[0]}, "
                                  f"entry {worst[1]}: C {got[j][worst]!r} vs CasADi {want[worst]!r}")


def test_compiled_plant_step_and_sensor_equal_the_python_world_on_every_plant(config, robot, library):
    plant_step, sense = CompiledFunction(library, "sim_plant_step"), CompiledFunction(library, "sim_sense")
    layout = world.world_layout(config.m)
    rng = np.random.default_rng(SEED + 1)
    qs = Sampler(config, robot, np.random.default_rng(SEED)).q(N_SAMPLES)
    worst = 0.0
    for k, q in enumerate(qs):
        spec = list(config.plants.values())[k % len(config.plants)]
        w = world.world_parameters(config, spec)
        v, u = (rng.uniform(config.omega_min, config.omega_max) for _ in range(2))
        h = config.period * (1.0 if k % 2 else rng.uniform(0.7, 1.3))   # a period of the config, or jittered
        want_q, want_v = world.servo_step(q, v, u, layout.unpack(w), h, config.platform)
        got_q, got_v = plant_step(q, v, u, w, h)
        z, odo, phi = rng.normal(0, 1, q.size), q[:3] + rng.normal(0, 0.01, 3), q[3:5] + rng.normal(0, 0.01, 2)
        want_meas, want_odo = world.sense(q, z, odo, phi, layout.unpack(w), config.platform)
        got_meas, got_odo = sense(q, z, odo, phi, w)
        for got, want in ((got_q, want_q), (got_v, want_v), (got_meas, want_meas), (got_odo, want_odo)):
            worst = max(worst, float(np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))))
    assert worst == 0.0, f"C world vs numpy world: relative {worst:.2e} (they are the same formula)"
    # the ideal plant is the Python plant's motion
    ideal = Plant(config)
    for q, u in zip(qs[:50], rng.uniform(config.omega_min, config.omega_max, (50, config.n_omega))):
        np.testing.assert_array_equal(plant_step(q, u, u, world.world_parameters(config, config.plant("ideal")),
                                                 config.period)[0],
                                      ideal.advance(q, u, config.period))


def test_compiled_measurement_equals_pinocchio_numeric_kinematics(config, robot, library):
    plant, compiled = Plant(config), CompiledFunction(library, "sim_measure")
    for q in Sampler(config, robot, np.random.default_rng(SEED)).q(N_SAMPLES):
        r, s_l = compiled(q)
        np.testing.assert_allclose(r, plant.measure(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(s_l, plant.mount_points(q)[0], rtol=0, atol=1e-12)
