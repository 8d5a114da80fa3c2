"""The entries of p that describe the robot rather than the task: what a fixed-geometry firmware
build (`pcvcc generate --fixed-geometry`, docs/your-firmware.md) turns into constants of its step,
and the check that refuses any other value for them.

A firmware that drives one robot sets the same limits, servo model and sensor figures every time;
only the task's gains and targets (and the monitors' thresholds, the operator's safety tuning)
change from task to task. Folded, the step does with constants what it did with those entries
(a bound that never binds, a lag of 0, a Kalman gain of 1 simplify away): fewer operations per
period, the same outputs. The folded step computes with its build's values whatever p says, so
its parameter check refuses any p whose folded entries differ from them (one flag per entry, as
pcvcc.controller.param_check's, which it extends), and the Python side says which in one line.

Which fields, and why (one place: `ROBOT_FIELDS` and the controller-settings block):

* `omega_min`, `omega_max`: the servos' velocity bounds, the robot's (config [robot]);
* `theta_min`, `theta_max`: the arms' joint limits, from their URDFs;
* `kkt_floor`: the damping floor of KK''s pivots, in the robot's lengths squared: a property of
  its kinematics' scale, set per robot, never per task;
* the controller-settings block (`ctl_delay` .. `mis_jitter`, pcvcc.controller.params
  CONTROLLER_SETTINGS): what the law is told about the robot's sensors and servos (the delay, the
  estimator's Kalman gains designed from the sensors' noise, the servos' lag model and feedback
  design, their acceleration limits, the servo-model monitors designed from the same figures).
  Every field of that block is folded, also one added to it later.

Not folded: the task's gains (zeta, sigma, alpha, rho, lambda1-3, b), targets (x_p, y_p,
theta_lp, theta_rp), its cycle, and the monitors' thresholds and windows (stale_periods,
track_lost_*, osc_*, innov_rate/threshold, mis_rate, ramp_*), which an operator may retune on a
running robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pcvcc.config.starts import runnable_config
from pcvcc.controller.param_check import params_refused
from pcvcc.controller.params import CONTROLLER_SETTINGS, ParamLayout, task_parameters
from pcvcc.errors import ConfigError, PcvccError

# The fields outside the controller-settings block that describe the robot (see the module docstring).
ROBOT_FIELDS = {
    "omega_min": "the servos' lower velocity bounds (the robot's)",
    "omega_max": "the servos' upper velocity bounds (the robot's)",
    "theta_min": "the arms' lower joint limits (their URDFs)",
    "theta_max": "the arms' upper joint limits (their URDFs)",
    "kkt_floor": "the damping floor of KK''s pivots, in the robot's lengths squared",
}
SETTINGS_WHY = "what the law is told about the robot's sensors and servos (the controller-settings block)"
DTYPES = {"double": np.float64, "float": np.float32}


def robot_fields(layout: ParamLayout) -> dict[str, str]:
    """The folded fields in layout order, each with why it describes the robot."""
    offset, size = layout.controller_settings
    out = {}
    for f in layout.fields:
        if f.name in ROBOT_FIELDS:
            out[f.name] = ROBOT_FIELDS[f.name]
        elif offset <= f.offset < offset + size:
            out[f.name] = SETTINGS_WHY
    assert set(ROBOT_FIELDS) <= set(out) and CONTROLLER_SETTINGS[0] in out, "the parameter layout lost a robot field"
    return out


class FixedEntryRefused(PcvccError):
    """A parameter vector whose folded entries are not the fixed-geometry build's values."""


@dataclass(frozen=True)
class FixedEntries:
    """The entries of p a fixed-geometry build computes with, and their values there.

    Attributes:
        layout: p's layout.
        indices: the folded entries of p, ascending.
        values: their values at the build's precision (a float build's are floats).
        precision: "double" or "float".
    """

    layout: ParamLayout
    indices: tuple[int, ...]
    values: tuple[float, ...]
    precision: str

    @property
    def by_index(self) -> dict[int, float]:
        return dict(zip(self.indices, self.values))

    def label(self, index: int) -> str:
        """Entry `index` as `p[theta_max][3]` (1-based, as the refusals of param_check count)."""
        f = next(f for f in self.layout.fields if f.offset <= index < f.offset + f.size)
        return f"p[{f.name}]" if f.size == 1 else f"p[{f.name}][{index - f.offset + 1}]"

    def differing(self, p) -> list[int]:
        """The folded entries of `p` (taken at the build's precision) that are not the build's."""
        given = np.asarray(p, dtype=float).astype(DTYPES[self.precision])
        return [i for i, v in zip(self.indices, self.values) if not given[i] == v]

    def refusal(self, p) -> str | None:
        """One line naming the first folded entry of `p` that differs from the build's (and how
        many more do), or None when every folded entry is the build's."""
        bad = self.differing(p)
        if not bad:
            return None
        i = bad[0]
        given = np.asarray(p, dtype=float).astype(DTYPES[self.precision])[i]
        more = f" (and {len(bad) - 1} more folded entries)" if len(bad) > 1 else ""
        return (f"{self.label(i)} = {self.words(given)} differs from the fixed-geometry build's "
                f"{self.words(self.by_index[i])}{more}: its step computes with the build's values")

    def words(self, value: float) -> str:
        """`value` at the build's precision in its shortest digits that read back as it ("1.5";
        a float build's 0.1 is "0.1", not the double nearest it)."""
        return str(DTYPES[self.precision](value)) if self.precision == "float" else repr(float(value))

    def check(self, p) -> None:
        """Refuse `p` unless every folded entry is the build's.

        Raises:
            FixedEntryRefused: naming the first entry that differs.
        """
        words = self.refusal(p)
        if words:
            raise FixedEntryRefused(words, value=self.differing(p))

    def flags(self, p: ca.SX) -> ca.SX:
        """One flag per entry of symbolic p: 1 where a folded entry differs from the build's (NaN
        included), 0 elsewhere."""
        fixed = self.by_index
        return ca.vertcat(*[(p[i] != fixed[i]) if i in fixed else ca.SX(0) for i in range(self.layout.size)])


def fixed_entries(config, precision: str | None = None) -> FixedEntries:
    """The folded entries of `config`'s p and the values every one of its tasks gives them (the
    tasks whose start the arms can take: pcvcc.config.starts.runnable_config).

    Raises:
        ConfigError: two tasks give a folded entry different values (then it does not describe
            the robot: the build cannot fix it), or no task can start.
    """
    precision = precision or config.precision
    if not all(task.initial.solved for task in config.tasks.values()):
        config = runnable_config(config)
    layout = ParamLayout.for_arms(config.m)
    indices = [i for name in robot_fields(layout) for f in [layout.field(name)]
               for i in range(f.offset, f.offset + f.size)]
    values, first = None, None
    for name, task in config.tasks.items():
        p = task_parameters(config, task)[indices]
        if values is None:
            values, first = p, name
        elif not np.array_equal(p, values):
            k = indices[int(np.flatnonzero(p != values)[0])]
            label = FixedEntries(layout, tuple(indices), (), precision).label(k)
            raise ConfigError(f"tasks {first!r} and {name!r} give {label} different values; a fixed-geometry "
                              f"build fixes it for every task", value=name)
    values = np.asarray(values).astype(DTYPES[precision]).astype(float)
    return FixedEntries(layout=layout, indices=tuple(indices), values=tuple(float(v) for v in values),
                        precision=precision)


def fixed_check_function(config, name: str, fixed: FixedEntries) -> ca.Function:
    """`name`(p) -> bad: param_check's flags, and a flag on each folded entry that differs from
    the fixed-geometry build's value (the build's <name>_check_params)."""
    layout = fixed.layout
    p = ca.SX.sym("p", layout.size)
    bad = ca.logic_or(params_refused(p, layout, config.max_delay_periods), fixed.flags(p))
    return ca.Function(name, [p], [ca.densify(bad)], ["p"], ["bad"], {"cse": True})
