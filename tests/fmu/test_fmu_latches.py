"""A latched stop holds through the FMU whatever the readings do next (issue 20): the robot, driven
closed loop on the ideal plant, then read 5 cm off where it is and stuck there, is stopped by the
innovation monitor (or, that monitor's threshold out of reach, by the tracking monitor 0.2 s
later); one reading of 1e308 (or -inf, or NaN) in q afterwards is an
input fault for its period, and the robot stays stopped with the latch showing, then and after."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from pcvcc.backends.setup import setup_task
from pcvcc.controller.faults import FAULT_INNOVATION, FAULT_INPUT, FAULT_TRACKING, MONITOR_FAULTS
from pcvcc.tasks.world import World

H = 1e-3
STUCK_K = 2000         # from t = 2 s (commands near 0.12 rad/s) the readings: stuck 5 cm off in x_sp
OFF_M = 0.05
SPIKE_AFTER = 5        # periods after the latch: the one reading of `huge` in q
AFTER = 100            # periods watched after the spike


def _slave(fmu_path, tmp_path, innov_threshold: float | None):
    md = read_model_description(str(fmu_path))
    unzipdir = extract(str(fmu_path), unzipdir=str(tmp_path / "unzipped"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="latches")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setInteger([vr["task"]], [1])   # ok-straight
    if innov_threshold is not None:
        slave.setReal([vr["innov_threshold"]], [innov_threshold])
    slave.exitInitializationMode()
    return slave, vr


@pytest.mark.parametrize("latch,innov_threshold", [(FAULT_INNOVATION, None), (FAULT_TRACKING, 1e9)],
                         ids=["innovation", "tracking"])
@pytest.mark.parametrize("huge", [1e308, -math.inf, math.nan], ids=["1e308", "-inf", "nan"])
def test_a_latched_stop_stays_stopped_after_a_huge_reading(config, fmu_model, tmp_path, latch, innov_threshold,
                                                           huge):
    setup = setup_task(config, "ok-straight")
    slave, vr = _slave(fmu_model.path, tmp_path, innov_threshold)
    vr_q = [vr[f"q[{i + 1}]"] for i in range(config.nq)]
    vr_omega = [vr[f"omega[{i + 1}]"] for i in range(config.n_omega)]
    world = World(config, setup.plant, setup.q0)

    def step(k: int, q: np.ndarray) -> tuple[int, np.ndarray]:
        slave.setReal(vr_q, list(q))
        slave.setInteger([vr["seq"]], [k + 1])   # every reading fresh
        slave.doStep(k * H, H)
        return slave.getInteger([vr["fault"]])[0], np.array(slave.getReal(vr_omega))

    moved, latched_at = 0.0, None
    for k in range(STUCK_K + 1000):
        if k == STUCK_K:
            stuck = world.q + np.r_[OFF_M, np.zeros(config.nq - 1)]
        fault, omega = step(k, world.q if k < STUCK_K else stuck)
        moved = max(moved, float(np.abs(omega).max()))
        if fault & MONITOR_FAULTS:
            latched_at = k
            break
        world.advance(omega, H)
    assert moved > 0.1                                       # the robot was moving ...
    assert latched_at is not None and fault & MONITOR_FAULTS == latch, (latched_at, fault)   # ... until this latch
    for k in range(latched_at + 1, latched_at + 1 + SPIKE_AFTER + AFTER):
        q = stuck.copy()
        spike = k == latched_at + 1 + SPIKE_AFTER
        if spike:
            q[1] = huge
        fault, omega = step(k, q)
        assert np.all(omega == 0), (k, omega)
        assert fault & latch, (k, fault)
        assert bool(fault & FAULT_INPUT) == spike, (k, fault)
    slave.terminate()
    slave.freeInstance()
