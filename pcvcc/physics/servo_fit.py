"""Knowing the servos: step responses of a MuJoCo plant's velocity servos, fitted by a first-order
lag with droop, v(t) = v_end + (v_start - v_end) exp(-t / tau).

What the law can be told is a first-order lag per channel (ControllerSettings.lag_s); what it
cannot be told is the droop, the velocity a proportional servo gives up against a steady load
(the arm's weight: kv (u - v) = load, so v = u - load / kv), which the law's position feedback
has to make up. Both are measured here, at the pose a task starts from:

1. the robot is placed there at rest and every servo commanded 0 for `HOLD_S`: the arm sags at
   its droop velocity, the platform stands;
2. one channel's command steps to its amplitude (the others stay at 0) for `RESPONSE_S`, its
   velocity sampled every physics step;
3. v_start is the velocity just before the step; tau and v_end are the least-squares fit of the
   response (scipy's curve_fit); droop = amplitude - v_end.

The wheels are stepped together (forward, the straight-line mode, which drives the platform's
whole mass: the channel the law's lag model matters for), and once against each other (turning on
the spot, a different inertia), reported beside them. The law is told one lag for both wheels (the
forward mode's) and one for every joint (the joints' mean): ControllerSettings' { wheels, joints }
form, which a config extending this one with an arm of another m inherits unchanged.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np
from scipy.optimize import curve_fit

from pcvcc.errors import PcvccError

HOLD_S = 0.05           # commands at 0 before the step [s]
RESPONSE_S = 0.1        # the response fitted [s]
JOINT_STEP = 0.02       # step amplitude of a joint [rad/s]: kv x it stays inside the effort limit
WHEEL_STEP = 0.1        # ... of a wheel [rad/s]


@dataclass(frozen=True)
class Fit:
    """One step response's fit.

    Attributes:
        channel: what was stepped ("phi_l+phi_r", a joint's name, ...).
        amplitude: the command after the step [rad/s].
        tau: the fitted time constant [s].
        v_start: the velocity just before the step [rad/s].
        v_end: the fitted final velocity [rad/s].
        droop: amplitude - v_end [rad/s].
        rms: RMS of the fit's residual [rad/s].
    """

    channel: str
    amplitude: float
    tau: float
    v_start: float
    v_end: float
    droop: float
    rms: float

    def to_json(self) -> dict:
        return asdict(self)


def _first_order(t: np.ndarray, tau: float, v_end: float, v_start: float) -> np.ndarray:
    return v_end + (v_start - v_end) * np.exp(-t / tau)


def fit_first_order(t: np.ndarray, v: np.ndarray, v_start: float, amplitude: float, channel: str = "") -> Fit:
    """The first-order fit of a step response v(t) (t from the step [s]) that started at v_start.

    Raises:
        PcvccError: the response does not look like a first-order one (no fit, or one whose
            time constant is not positive and finite).
    """
    t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    # a start guess from the 63 % crossing
    span = v[-1] - v_start
    crossed = np.nonzero(np.abs(v - v_start) >= 0.632 * abs(span))[0] if span != 0 else []
    tau0 = float(t[crossed[0]]) if len(crossed) and t[crossed[0]] > 0 else (t[-1] - t[0]) / 5
    try:
        (tau, v_end), _ = curve_fit(lambda tt, a, b: _first_order(tt, a, b, v_start), t, v, p0=(tau0, v[-1]),
                                    bounds=([1e-9, -np.inf], [np.inf, np.inf]), maxfev=10000)
    except (RuntimeError, ValueError) as exc:
        raise PcvccError(f"the step response of {channel or 'a servo'} has no first-order fit: {exc}") from exc
    rms = float(np.sqrt(np.mean((_first_order(t, tau, v_end, v_start) - v) ** 2)))
    if not (np.isfinite(tau) and tau > 0):
        raise PcvccError(f"the step response of {channel or 'a servo'} fits no positive time constant ({tau})")
    return Fit(channel=channel, amplitude=float(amplitude), tau=float(tau), v_start=float(v_start),
               v_end=float(v_end), droop=float(amplitude - v_end), rms=rms)


def step_response(model: mujoco.MjModel, data: mujoco.MjData, actuators: np.ndarray, dofs: np.ndarray,
                  command: np.ndarray, *, hold_s: float = HOLD_S, response_s: float = RESPONSE_S
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hold every actuator at 0 for hold_s, then at `command` for response_s, from `data`'s state.

    Args:
        actuators: the actuators commanded (command's order).
        dofs: the dofs whose velocities are recorded.
        command: the command after the step, one per actuator [rad/s].

    Returns:
        (t, v, v_start): times from the step [s] (one per physics step), the dofs' velocities at
        those times (len(t), len(dofs)), and their velocities just before the step.
    """
    data.ctrl[actuators] = 0.0
    mujoco.mj_step(model, data, nstep=max(1, int(round(hold_s / model.opt.timestep))))
    v_start = data.qvel[dofs].copy()
    data.ctrl[actuators] = command
    n = int(round(response_s / model.opt.timestep))
    t, v = np.empty(n), np.empty((n, len(dofs)))
    for k in range(n):
        mujoco.mj_step(model, data)
        t[k] = (k + 1) * model.opt.timestep
        v[k] = data.qvel[dofs]
    return t, v, v_start


@dataclass
class Identification:
    """Every servo of a MuJoCo plant, identified at one task's start pose.

    Attributes:
        plant: the plant's name; task: the task whose start pose was used.
        fits: the wheels together, each joint (left arm, then right), then the wheels against
            each other (turning on the spot).
        wheels_s: what the law is told for both wheels: their forward-mode tau [s].
        joints_s: ... for every joint: the mean of the joints' tau [s].
        responses: channel -> (t, v, v_start) of its step, for the figure.
    """

    plant: str
    task: str
    fits: list[Fit]
    wheels_s: float
    joints_s: float
    responses: dict

    def to_json(self) -> dict:
        return dict(plant=self.plant, task=self.task, lag_s=dict(wheels=self.wheels_s, joints=self.joints_s),
                    fits=[f.to_json() for f in self.fits])


def identify_servos(config, plant, q0: np.ndarray, task: str = "") -> Identification:
    """Step every servo of the MuJoCo plant `plant` (a PlantSpec) with the robot placed at q0.

    Each step starts from a fresh placement, so no channel's response depends on another's.
    """
    from pcvcc.physics.mujoco_world import scene_for

    scene = scene_for(config, plant)
    model, data = scene.model, mujoco.MjData(scene.model)
    names = ["phi_l", "phi_r"] + [model.joint(model.dof_jntid[d]).name for d in scene.dof_angles[2:]]
    n = len(scene.actuators)
    cases = [("phi_l+phi_r", [0, 1], [WHEEL_STEP, WHEEL_STEP])]
    cases += [(names[i], [i], [JOINT_STEP]) for i in range(2, n)]
    cases += [("phi_r-phi_l", [0, 1], [-WHEEL_STEP, WHEEL_STEP])]
    fits, responses = [], {}
    for label, channels, amplitudes in cases:
        scene.place(data, q0)
        command = np.zeros(n)
        command[channels] = amplitudes
        t, v, v_start = step_response(model, data, scene.actuators, scene.dof_angles[channels], command)
        # a pair is fitted on its mean (forward) or its half-difference (turning): one mode
        sign = np.sign(amplitudes)
        mode_v, mode_start = (v * sign).mean(axis=1), float((v_start * sign).mean())
        fits.append(fit_first_order(t, mode_v, mode_start, abs(amplitudes[0]), label))
        responses[label] = (t, mode_v, mode_start)
    # told per group (ControllerSettings' { wheels, joints } form, which any m can inherit): the
    # wheels' forward mode, the joints' mean
    wheels, joints = fits[0].tau, float(np.mean([f.tau for f in fits[1:n - 1]]))
    return Identification(plant=plant.name, task=task, fits=fits, wheels_s=wheels, joints_s=joints,
                          responses=responses)
