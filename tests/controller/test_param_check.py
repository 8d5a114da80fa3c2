"""The checks of what is set, not computed: a parameter outside its range (or breaking a relation)
is refused, by the generated C as by CasADi, and the step never sees it; a memory the step could
not have written is refused on restore."""

from __future__ import annotations

import numpy as np
import pytest

from pcvcc.backends.setup import check_parameters
from pcvcc.codegen.shared_library import CompiledFunction, load_library
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.param_check import check_functions, refused_entries
from pcvcc.controller.params import ParamLayout, param_ranges, task_parameters
from pcvcc.errors import ConfigError


@pytest.fixture(scope="module")
def layout(config):
    return ParamLayout.for_arms(config.m)


@pytest.fixture(scope="module")
def p0(config):
    return task_parameters(config, config.task("ok-straight"))


def _with(layout, p, name, value, entry=0):
    q = p.copy()
    q[layout.field(name).offset + entry] = value
    return q


def test_every_tasks_parameters_on_every_plant_pass(config):
    for task in config.tasks.values():
        for plant in config.plants.values():
            assert refused_entries(config, task_parameters(config, task, settings=plant.controller)) == []


@pytest.mark.parametrize("name, value, entry", [
    ("zeta", -1.0, 0), ("zeta", np.nan, 0), ("sigma", np.inf, 0), ("kkt_floor", 0.0, 0),
    ("omega_min", 0.1, 3), ("omega_max", -0.1, 0), ("gain_x", 0.0, 4), ("gain_x", 1.5, 0),
    ("lag_decay", 1.0, 2), ("stale_periods", 2.5, 0), ("stale_periods", 0.0, 0), ("ctl_delay", 3.0, 0),
    ("b", 0.0, 0), ("osc_rate", 1.1, 0), ("innov_sigma", 0.0, 7),
])
def test_an_entry_outside_its_range_is_refused_and_named(config, layout, p0, name, value, entry):
    bad = refused_entries(config, _with(layout, p0, name, value, entry))
    assert bad == [layout.field(name).offset + entry]
    with pytest.raises(ConfigError, match=name):
        check_parameters(config, _with(layout, p0, name, value, entry), "this test")


def test_limits_the_wrong_way_round_are_refused(config, layout, p0):
    f = layout.field("theta_min")
    p = _with(layout, p0, "theta_max", p0[f.offset + 2] - 0.1, entry=2)
    assert refused_entries(config, p) == [layout.field("theta_max").offset + 2]


def test_the_compiled_check_equals_casadis(c_model, config, layout, p0):
    compiled = CompiledFunction(load_library(c_model.build.library), "sim_check_params")
    f = check_functions(config, "x")["params"]
    rng = np.random.default_rng(4)
    for _ in range(200):
        p = p0.copy()
        idx = rng.integers(0, p.size, 3)
        p[idx] = rng.choice([np.nan, np.inf, -1.0, 0.0, 0.5, 2.0, 1e10, -1e10], 3)
        np.testing.assert_array_equal(np.asarray(compiled(p)[0]).ravel(), np.asarray(f(p)).ravel())


def test_a_memory_the_step_could_not_have_written_is_refused(config):
    f = check_functions(config, "x")["memory"]
    layout = memory_layout(config.m, config.max_delay_periods)
    mem, s = np.zeros(layout.size), np.zeros(6)
    assert not np.any(np.asarray(f(s, mem)[1])) and not np.any(np.asarray(f(s, mem)[0]))
    for name, value in (("lost_latched", 2.0), ("readings", -1.0), ("stale", 0.5), ("osc", 1.5), ("q_est", np.nan),
                        ("innov", -1.0)):
        bad = mem.copy()
        bad[layout.field(name).offset] = value
        flags = np.asarray(f(s, bad)[1]).ravel()
        assert np.flatnonzero(flags).tolist() == [layout.field(name).offset], name
    assert np.asarray(f(np.array([np.inf, 0, 0, 0, 0, 0]), mem)[0]).ravel()[0] == 1


def test_each_range_is_declared_finite(config):
    for name, rng in param_ranges(config.max_delay_periods).items():
        assert np.isfinite(rng.lo) and np.isfinite(rng.hi) and rng.lo <= rng.hi, name
