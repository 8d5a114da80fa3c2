"""The sampled law against the continuous-time DNN (Eq. 27, integrated implicitly)."""

from __future__ import annotations

import numpy as np

from pcvcc.backends.reference import continuous_reference
from pcvcc.backends.python import run_python
from pcvcc.backends.setup import setup_task


def test_sampled_law_approaches_the_continuous_reference_as_the_rate_rises(config):
    # the first 2 s of the task (its busiest stretch of the "O"): the whole task at 4 kHz is 40 000
    # Python steps, a command's job
    grid = np.linspace(0.0, 2.0, 41)            # common instants of every rate
    diffs = {}
    for rate in (250.0, 1000.0, 4000.0):
        setup = setup_task(config, "ok-straight", rate_hz=rate)
        log = run_python(setup, steps=int(round(2.0 * rate)))
        idx = np.searchsorted(log.col("t"), grid - 1e-9)
        q_sampled = log.data[idx, 1:1 + 5 + 2 * config.m]
        if rate == 250.0:
            ref = continuous_reference(setup, grid)
        diffs[rate] = np.max(np.abs(q_sampled - ref["q"]))
    assert diffs[4000.0] < diffs[1000.0] < diffs[250.0], diffs
    assert diffs[4000.0] < diffs[250.0] / 4


def test_continuous_reference_tracks_the_path(config):
    setup = setup_task(config, "ok-straight")
    ref = continuous_reference(setup, np.linspace(0.0, 10.0, 101))
    assert np.max(np.linalg.norm(ref["r"] - ref["r_p"], axis=1)) < 1e-5
