"""Through the FMU on the MuJoCo plant: fmpy's FMU2Slave against the same physics equals the
Python backend step for step."""

from __future__ import annotations

import numpy as np

from pcvcc.backends.fmu import prepare_fmu, run_fmu
from pcvcc.backends.python import run_python
from pcvcc.tasks.log import log_columns


def test_a_second_of_ok_straight_on_mujoco_through_the_fmu_equals_the_python_backend(config, c_model, fmu_model,
                                                                                    first_second):
    setup = first_second(config, "ok-straight", "mujoco")
    fmu = run_fmu(setup, prepare_fmu(setup, generated_root=c_model.generated_root, fmu_path=fmu_model.path))
    python = run_python(setup)
    assert fmu.data.shape == python.data.shape == (1001, len(log_columns(config.m)))
    for j, name in enumerate(log_columns(config.m)):
        np.testing.assert_array_equal(fmu.data[:, j], python.data[:, j], err_msg=f"column {name}")
    assert fmu.meta["plant"] == "mujoco" and not np.any(fmu.col("fault"))
