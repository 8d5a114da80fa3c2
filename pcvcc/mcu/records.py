"""The states the MCU programs step on, and their outputs, as the programs' binary files.

States are the bench's (pcvcc.bench.states): the ok-straight closed loop of the Python backend
gives t, q and s of every period, the task's path r_p and r_p', and the step is replayed in
order from the run's initial memory, each period's memory the previous period's next memory,
with the sensor's seq = k + 1 and a command held one period, as run_python feeds them. The
replay's omega must equal the log's (checked), so the recorded inputs are exactly what the step
saw. Every `every`-th period is written for the target; the memory ports (every input X with an
output X_next) follow the fed inputs in the files.

File layouts: firmware_sim/mcu/mcu_steps.c's docstring.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcvcc.backends.setup import TaskSetup
from pcvcc.bench.states import sample_states
from pcvcc.config.schema import SOLVERS, Config
from pcvcc.controller.ports import MEMORY_PORTS, STEP_IN
from pcvcc.errors import PcvccError

MAGIC_STATES, MAGIC_OUTPUTS, MAGIC_LOG = 0x53564350, 0x4F564350, 0x4C564350
# the step's inputs the programs fill: pcvcc_step_in's members (every input but the parameters and
# the memory, in port order), then p; the memory follows (pcvcc_memory)
FED = tuple(p.name for p in STEP_IN if p.name != "p" and p.name not in MEMORY_PORTS) + ("p",)
DTYPES = {"double": np.dtype("<f8"), "float": np.dtype("<f4")}


@dataclass(frozen=True)
class StepStates:
    """Consecutive periods of a closed loop and the step's full inputs there.

    Attributes:
        setup: the task's setup (its step is the double CasADi step).
        periods: the log rows (period indices) recorded.
        inputs: input name -> N x size, every input of the step (memory included).
        memory: the memory inputs' names, in port order.
        outputs: output name -> N x size, the CasADi step's outputs on these inputs.
    """

    setup: TaskSetup
    periods: np.ndarray
    inputs: dict[str, np.ndarray]
    memory: tuple[str, ...]
    outputs: dict[str, np.ndarray]

    @property
    def n(self) -> int:
        return len(self.periods)


def memory_ports(step) -> tuple[str, ...]:
    """Inputs X of the step that have an output X_next, in port order (pcvcc_memory's fields)."""
    return tuple(name for name in step.name_in() if f"{name}_next" in step.name_out())


def record_states(config: Config, *, every: int = 50) -> StepStates:
    """The bench's states of the ok-straight loop (pcvcc.bench.states.sample_states: the Python
    backend's run, the step replayed over it and checked against it), every `every`-th period.

    Args:
        config: the robot config (double: the recording is CasADi's).
        every: keep every `every`-th period (50: 201 states of a 10 s task at 1 kHz).

    Raises:
        PcvccError: the step has inputs the MCU programs do not feed, or the replay does not
            reproduce the run.
    """
    states = sample_states(config.at_precision("double")).every(every)
    step = states.setup.step
    memory = memory_ports(step)
    unknown = [n for n in step.name_in() if n not in FED and n not in memory]
    if unknown:
        raise PcvccError(f"the step takes {unknown}, which firmware_sim/mcu/mcu_steps.c and pcvcc/mcu/records.py do "
                         f"not feed: teach them", value=unknown, allowed=FED + memory)
    return StepStates(setup=states.setup, periods=states.rows, inputs=dict(zip(step.name_in(), states.inputs())),
                      memory=memory, outputs=states.step_outputs())


def write_states(states: StepStates, path: Path, precision: str) -> Path:
    """The states file of mcu_steps.c at `precision` (a float file holds the nearest floats)."""
    dtype = DTYPES[precision]
    solver = SOLVERS.index(states.setup.task.solver)
    blocks = [states.inputs[name] for name in FED] + [states.inputs[name] for name in states.memory]
    data = np.hstack(blocks).astype(dtype)
    n_mem = sum(states.inputs[name].shape[1] for name in states.memory)
    header = np.array([MAGIC_STATES, dtype.itemsize, states.n, solver, data.shape[1],
                       states.inputs["q"].shape[1], states.inputs["p"].shape[1], n_mem], dtype="<u4")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header.tobytes() + np.ascontiguousarray(data).tobytes())
    return path


@dataclass(frozen=True)
class StepOutputs:
    """What mcu_steps wrote.

    Attributes:
        ticks: per state, the emulator's clock ticks of the call (0 on the host).
        overhead_ticks: ticks of an empty measurement (the two clock reads).
        stack: per state, the stack the call used (painted) [bytes].
        status: per state, the step's return value.
        values: output name -> N x size (outputs, then next memory as "<name>_next").
        raw: N x reals, every output and next memory entry, at the file's precision.
    """

    ticks: np.ndarray
    overhead_ticks: int
    stack: np.ndarray
    status: np.ndarray
    values: dict[str, np.ndarray]
    raw: np.ndarray


def read_outputs(path: Path, step, precision: str) -> StepOutputs:
    """Read mcu_steps.c's outputs file, decoding the flat outputs by the step's port names."""
    dtype = DTYPES[precision]
    blob = Path(path).read_bytes()
    header = np.frombuffer(blob[:32], dtype="<u4")
    if header[0] != MAGIC_OUTPUTS or header[1] != dtype.itemsize:
        raise PcvccError(f"{path} is not a {precision} outputs file of mcu_steps", value=str(path))
    n, n_out, n_mem = int(header[2]), int(header[3]), int(header[4])
    record = 16 + (n_out + n_mem) * dtype.itemsize
    body = blob[32:]
    if len(body) != n * record:
        raise PcvccError(f"{path} holds {len(body)} bytes of states, expected {n} x {record}", value=str(path))
    rec = np.frombuffer(body, dtype=np.dtype([("meta", "<u4", 4), ("reals", dtype, n_out + n_mem)]))
    memory = memory_ports(step)
    names = [o for o in step.name_out() if not (o.endswith("_next") and o[:-5] in memory)]
    names += [f"{m}_next" for m in memory]
    values, col = {}, 0
    for name in names:
        size = step.nnz_out(step.index_out(name))
        values[name] = rec["reals"][:, col:col + size].astype(float)
        col += size
    if col != n_out + n_mem:
        raise PcvccError(f"{path}: {n_out + n_mem} reals per state, the step's outputs are {col}", value=str(path))
    return StepOutputs(ticks=rec["meta"][:, 0].astype(np.int64), overhead_ticks=int(header[5]),
                       stack=rec["meta"][:, 1].astype(np.int64), status=rec["meta"][:, 2].view(np.int32),
                       values=values, raw=np.array(rec["reals"]))


@dataclass(frozen=True)
class LoopLog:
    """What mcu_loop wrote: per period t [s], q, omega [rad/s], the true tracking error [m], fault."""

    t: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    track_err: np.ndarray
    fault: np.ndarray


def read_loop_log(path: Path) -> LoopLog:
    blob = Path(path).read_bytes()
    header = np.frombuffer(blob[:16], dtype="<u4")
    if header[0] != MAGIC_LOG:
        raise PcvccError(f"{path} is not a log of mcu_loop", value=str(path))
    n, nq, n_omega = (int(v) for v in header[1:4])
    data = np.frombuffer(blob[16:], dtype="<f8")
    width = 1 + nq + n_omega + 2
    if data.size != n * width:
        raise PcvccError(f"{path}: {data.size} doubles, expected {n} periods of {width}", value=str(path))
    data = data.reshape(n, width)
    return LoopLog(t=data[:, 0], q=data[:, 1:1 + nq], omega=data[:, 1 + nq:1 + nq + n_omega],
                   track_err=np.sqrt(data[:, -2]), fault=data[:, -1])
