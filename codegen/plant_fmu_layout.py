"""The plant FMU's variables, for FMI 2.0 and 3.0, laid out from the resolved model alone.

The plant FMU (firmware_sim/plant_fmu/plant_fmu.h) is the harness's simulated world: the servos'
commands in, the true state, the hand points and the reading with its sequence number and age
out, the plant's settings as fixed parameters with their declared ranges. As for the
controller's FMU (codegen/fmu_layout.py), this list is the one place the variables are named:
the XML, the wrapper's plant_fmu_config.h and the documentation are rendered from it.
"""

from __future__ import annotations

import hashlib
import json
import sys
import uuid
from dataclasses import asdict

from pcvcc.codegen import fmu_layout as fl
from pcvcc.codegen.contract import Resolved

LAYOUT_VERSION = 1   # part of the GUID: bump when the variables or the core's contract change
NO_LIMIT = 1e300     # a servo's velocity limit that never saturates [rad/s] (pcvcc/tasks/world.py)
BELOW_ONE = 1.0 - sys.float_info.epsilon / 2   # the largest double below 1: a share of (0, 1]
INT_MAX = 2 ** 31 - 1
# a finite Real: the whole range of doubles
FINITE = (-sys.float_info.max, sys.float_info.max)


def model_identifier(resolved: Resolved) -> str:
    """The plant FMU's modelIdentifier: "pcvcc_<model>_plant"."""
    return f"pcvcc_{resolved.model.name}_plant"


def _ranged(lo: float, hi: float) -> str:
    if (lo, hi) == FINITE:
        return "a finite number"
    if hi == BELOW_ONE:
        return f"{lo:g} <= x < 1"
    return f"{lo:g} <= x <= {hi:g}"


def plant_variables(resolved: Resolved, fmi: int = 2) -> list[fl.Variable]:
    """The plant FMU's variables in modelDescription order (value reference = position)."""
    fl.check_fmi(fmi)
    model = resolved.model
    m, nq, n = model.m, model.nq, model.n_omega
    _, task = fl.default_task(resolved)
    max_delay = max(max(p.age_max for p in resolved.plants), 0)
    q_entries = fl._q_entries(m)
    q_units = [u for _, u, _ in q_entries]
    omega_texts = fl._omega_entries(m)
    b = fl._Builder(fmi)
    if fmi == 3:
        b.scalar(name="time", type="Real", causality="independent", variability="continuous", target="TIME",
                 offset=0, unit="s", description="simulation time")

    def vector(name, target, texts, units, whole, causality, variability, rng, starts=None):
        lo, hi = rng
        b.vector(name, target, 0, units=units, entry_texts=texts, whole=whole, starts=starts, type="Real",
                 causality=causality, variability=variability,
                 min=None if lo == FINITE[0] else lo, max=None if hi == FINITE[1] else hi)

    servo = [f"servo {t}" for t in omega_texts]
    vector("omega", "OMEGA", [f"command {t} [rad/s]" for t in omega_texts], ["rad/s"] * n,
           "the servos' commands (the controller's omega) [rad/s]", "input", "continuous", FINITE, [0.0] * n)
    vector("q0", "Q0", [f"start {t}" for _, _, t in q_entries], q_units, "the start configuration (the task's)",
           "parameter", "fixed", FINITE, list(task.q0))

    def integer(name, target, text, lo, hi, start):
        b.scalar(name=name, type="Integer", causality="parameter", variability="fixed", target=target, offset=0,
                 description=text, min=lo, max=hi, start=(start,))

    integer("age_min", "AGE_MIN", f"each reading is at least this many periods old (0..{max_delay}, the delay "
            "line this model is generated with)", 0, max_delay, 0)
    integer("age_max", "AGE_MAX", "each reading is at most this many periods old (uniform in age_min..age_max; "
            "age_min = age_max: a fixed delay)", 0, max_delay, 0)
    integer("age_known", "AGE_KNOWN", "1: the output age is each reading's age; 0: it is -1 (not told)", 0, 1, 0)
    integer("dropout_every", "DROPOUT_EVERY", "readings go missing about every this many periods (0: never)",
            0, INT_MAX, 0)
    integer("dropout_min", "DROPOUT_MIN", "a dropout lasts at least this many periods", 0, INT_MAX, 0)
    integer("dropout_max", "DROPOUT_MAX", "a dropout lasts at most this many periods (below dropout_every)",
            0, INT_MAX, 0)
    b.scalar(name="jitter", type="Real", causality="parameter", variability="fixed", target="JITTER", offset=0,
             unit="1", description="each period's true length is uniform in (1 +- jitter) h", min=0.0,
             max=BELOW_ONE, start=(0.0,))
    integer("seed", "SEED", "seed of the noise, age, dropout and jitter generators", 0, INT_MAX, 1)
    vector("lag", "LAG", [f"first-order lag tau of {t} [s] (0: none)" for t in servo], ["s"] * n,
           "each servo's first-order lag tau (0: none) [s]", "parameter", "fixed", (0.0, FINITE[1]), [0.0] * n)
    vector("vel_limit", "VEL_LIMIT", [f"velocity saturation of {t} (1e300: none)" for t in servo], ["rad/s"] * n,
           "each servo's velocity saturation (1e300: none) [rad/s]", "parameter", "fixed", (0.0, NO_LIMIT),
           [NO_LIMIT] * n)
    vector("accel_limit", "ACCEL", [f"acceleration limit of {t} [rad/s2] (0: none)" for t in servo],
           ["rad/s2"] * n, "each servo's acceleration limit (0: none) [rad/s2]", "parameter", "fixed",
           (0.0, FINITE[1]), [0.0] * n)
    b.scalar(name="slip", type="Real", causality="parameter", variability="fixed", target="SLIP", offset=0,
             unit="1", description="the platform moves with (1 - slip) of its wheel rates", min=0.0, max=BELOW_ONE,
             start=(0.0,))
    vector("encoder", "ENC_RES", [f"encoder resolution of {t} (0: exact)" for _, _, t in q_entries], q_units,
           "the encoder resolution of each entry of q (0: exact)", "parameter", "fixed", (0.0, FINITE[1]),
           [0.0] * nq)
    vector("noise", "NOISE", [f"standard deviation of the Gaussian noise on {t}" for _, _, t in q_entries], q_units,
           "the standard deviation of the Gaussian noise on each entry of q", "parameter", "fixed",
           (0.0, FINITE[1]), [0.0] * nq)
    integer("odometry", "ODOMETRY", "1: the pose reading is dead-reckoned from the wheel encoders; 0: a localiser's",
            0, 1, 0)
    vector("q", "Q", [f"true {t}" for _, _, t in q_entries], q_units, "the true configuration", "output",
           "discrete", FINITE)
    vector("v", "V", [f"velocity of {t} [rad/s]" for t in servo], ["rad/s"] * n, "the servos' velocities [rad/s]",
           "output", "discrete", FINITE)
    vector("r", "R", [f"true {t} [m]" for t in fl._point_entries()], ["m"] * 6, "the true hand points r(q) [m]",
           "output", "discrete", FINITE)
    vector("q_meas", "Q_MEAS", [f"measured {t}" for _, _, t in q_entries], q_units,
           "the reading delivered (the controller's q input)", "output", "discrete", FINITE)
    b.scalar(name="seq", type="Integer", causality="output", variability="discrete", target="SEQ", offset=0,
             description="the reading's number, from 1 (unchanged: no new reading; the controller's seq input)")
    b.scalar(name="age", type="Real", causality="output", variability="discrete", target="AGE", offset=0,
             unit="1", description="the reading's age [periods], -1 when not told (the controller's age input)")
    return b.out


def ranges(v: fl.Variable) -> tuple[float, float, str]:
    """(min, max, in words) a set of v is checked against."""
    lo = FINITE[0] if v.min is None else float(v.min)
    hi = FINITE[1] if v.max is None else float(v.max)
    return lo, hi, _ranged(lo, hi)


def plant_guid(resolved: Resolved, fmi: int = 2) -> str:
    """The plant FMU's GUID (FMI 3.0: instantiation token): a name-based UUID of a digest of the
    resolved model and the variable layout, so the same inputs give the same GUID."""
    data = dict(layout_version=LAYOUT_VERSION, fmi=fmi, resolved=resolved.to_dict(),
                variables=[asdict(v) for v in plant_variables(resolved, fmi)])
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
    return "{" + str(uuid.uuid5(uuid.uuid5(uuid.NAMESPACE_URL, "pcvcc:plant-fmu"), digest)) + "}"
