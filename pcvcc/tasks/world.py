"""The robot as its sensors and motors make it: a plant of the config's plant table (issue 11).

The formulas are written once (`servo_step`, `sense`), for numpy and for CasADi: the Python world
evaluates them on numpy arrays, codegen emits their SX twins as the generated plant step and
sensor (the C world of firmware_sim/world/pcvcc_world.c calls those), so that Python and C agree to
the bit. What only orchestrates (the delay line, ages, dropouts, jitter, the random generator) is
written in both.

- Servos: each channel's command is saturated at `velocity_limit`, and its velocity follows it
  with a first-order lag, v' = (u - v)/tau, integrated exactly: v(t) = u + (v0 - u) e^(-t/tau).
  The platform moves with (1 - slip) of its wheels' rates; the wheel angles turn with the wheels.
  The configuration integrates N(q) v(t) (RK4, PLANT_SUBSTEPS steps per period).
- Sensors: wheel and joint angles are quantised to `encoder_rad` (round to nearest) plus Gaussian
  noise; the pose (x_sp, y_sp, mu) is the true one plus Gaussian noise (a localiser) or is
  dead-reckoned from the wheel encoders along arcs (`base_pose = "odometry"`, which no slip can
  be seen in).
- Servo acceleration: with `accel_limit` a servo's velocity changes by at most accel_limit x the
  time since the period began (its lag response's slope capped).
- Delay: the reading the controller gets in period k was taken in period k - delay (the first
  reading until then), with its own sequence counter; with `age_periods = [a, b]` the delay of
  each period is drawn from a..b (told to the step as its input `age` when `age_known`); with
  `dropout` the readings go missing now and then (the old one delivered again, seq unchanged).
- Jitter: with `period_jitter` each control period's true duration varies (World.advance); the
  controller reads the true time.

Every metric of a run is computed on the true state, never on the readings.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import casadi as ca
import numpy as np

from pcvcc.config.schema import Config, PlantSpec
from pcvcc.layout import Layout
from pcvcc.model.platform import Platform
from pcvcc.tasks.noise import EVENTS, JITTER, Normal, Random

PLANT_SUBSTEPS = 4  # RK4 steps per control period
NO_LIMIT = 1e300   # the velocity limit of a servo that does not saturate [rad/s]

# name, size ("n" = 2 + 2m velocities, "nq" = 5 + 2m configuration entries), unit, description
_FIELDS: tuple[tuple[str, str, str, str], ...] = (
    ("lag_half", "n", "1", "each servo's lag decay over half an RK4 substep, exp(-h / (2 substeps tau)); 0: none"),
    ("vel_limit", "n", "rad/s", "each servo's velocity saturation (1e300: none)"),
    ("accel", "n", "rad/s2", "each servo's acceleration limit (0: none)"),
    ("slip", "1", "1", "the platform moves with (1 - slip) of its wheel rates"),
    ("enc_res", "nq", "rad", "encoder resolution of each entry of q (0: exact)"),
    ("noise", "nq", "", "standard deviation of the Gaussian noise on each entry of q [m or rad]"),
    ("odometry", "1", "1", "1: the pose reading is dead-reckoned from the wheel encoders"),
)

# The array operations the formulas need, for each kind of array they run on.
NUMPY = SimpleNamespace(cos=np.cos, sin=np.sin, floor=np.floor, where=np.where,
                        clamp=lambda x, lo, hi: np.minimum(np.maximum(x, lo), hi),
                        stack=lambda *parts: np.concatenate([np.atleast_1d(p) for p in parts]))
CASADI = SimpleNamespace(cos=ca.cos, sin=ca.sin, floor=ca.floor, where=ca.if_else,
                         clamp=lambda x, lo, hi: ca.fmin(ca.fmax(x, lo), hi), stack=ca.vertcat)


def arc_pose(pose, d_left, d_right, pf: Platform, ops=NUMPY):
    """The platform pose (x_sp, y_sp, mu) after its wheels turn by d_left and d_right [rad], along
    the arc they draw (Eqs. 1-8, exact for constant wheel rates): the controller's prediction
    and the odometry use the same formula."""
    ds = pf.r_w / 2.0 * (d_left + d_right)
    dmu = pf.r_w / (2.0 * pf.a) * (d_right - d_left)
    heading = pose[2] + dmu / 2
    return ops.stack(pose[0] + ds * ops.cos(heading), pose[1] + ds * ops.sin(heading), pose[2] + dmu)


def world_layout(m: int) -> Layout:
    """The layout of a plant's data vector w for arms of m joints."""
    return Layout.of(_FIELDS, {"1": 1, "n": 2 + 2 * m, "nq": 5 + 2 * m})


def world_parameters(config: Config, plant: PlantSpec) -> np.ndarray:
    """The data vector w of `plant` at the config's period."""
    n, nq = config.n_omega, config.nq
    dt_half = config.period / (2 * PLANT_SUBSTEPS)
    lag = np.asarray(plant.lag_s or (0.0,) * n, dtype=float)
    enc = np.r_[np.zeros(3), np.full(nq - 3, plant.encoder_rad)]
    noise = np.r_[plant.pose_noise, np.zeros(2), np.full(nq - 5, plant.joint_noise_rad)]
    return world_layout(config.m).pack(dict(
        lag_half=[np.exp(-dt_half / tau) if tau > 0 else 0.0 for tau in lag],
        vel_limit=plant.velocity_limit or (NO_LIMIT,) * n, accel=plant.accel_limit or (0.0,) * n, slip=plant.slip, enc_res=enc, noise=noise,
        odometry=1.0 if plant.base_pose == "odometry" else 0.0))


def _rates(q, v, pf: Platform, slip, ops):
    """q' = N(q) v, the platform moving with (1 - slip) of the wheels' rates (Eqs. 1-3, the notes'
    r_w / (2a)); wheel angles and joints integrate their rates."""
    move = 1 - slip
    forward = pf.r_w / 2.0 * (v[0] + v[1]) * move
    return ops.stack(forward * ops.cos(q[2]), forward * ops.sin(q[2]), pf.r_w / (2.0 * pf.a) * (v[1] - v[0]) * move,
                     v)


def servo_step(q, v, u, w: dict, h: float, pf: Platform, ops=NUMPY, substeps: int = PLANT_SUBSTEPS):
    """The configuration and servo velocities after the command u is held for h seconds.

    Args:
        q: configuration (5 + 2m); v: the servos' velocities (2 + 2m) [rad/s]; u: the command
            [rad/s]; w: the plant's data, unpacked (world_layout).

    Returns:
        (q_next, v_next).
    """
    u = ops.clamp(u, -w["vel_limit"], w["vel_limit"])
    lag = w["lag_half"]
    # v at each half substep m: u + (v0 - u) lag^m; with no lag (0) the servo is at u from t = 0+
    decay = ops.where(lag > 0, 1.0, 0.0)
    gap = v - u
    dt = h / substeps
    accel = w["accel"]
    limited = accel > 0

    def at(decay, elapsed):
        """The servo's velocity `elapsed` seconds into the period: the lag's response, changed from
        v by at most accel elapsed (an acceleration limit: the response's slope is capped at accel,
        and once the capped ramp meets the response the servo follows it, slower than accel)."""
        free = u + gap * decay
        reach = accel * elapsed
        return ops.where(limited, v + ops.clamp(free - v, -reach, reach), free)

    for i in range(substeps):
        v0 = at(decay, i * dt)
        decay = decay * lag
        v1 = at(decay, i * dt + dt / 2)
        decay = decay * lag
        v2 = at(decay, (i + 1) * dt)
        k1 = _rates(q, v0, pf, w["slip"], ops)
        k2 = _rates(q + dt / 2 * k1, v1, pf, w["slip"], ops)
        k3 = _rates(q + dt / 2 * k2, v1, pf, w["slip"], ops)
        k4 = _rates(q + dt * k3, v2, pf, w["slip"], ops)
        q = q + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q, at(decay, h)


def sense(q, z, odo, phi_prev, w: dict, pf: Platform, ops=NUMPY):
    """A reading of the configuration q.

    Args:
        q: the true configuration; z: standard normal deviates, one per entry (0 where the noise
            is 0); odo: the dead-reckoned pose (3) and phi_prev the wheel readings (2) of the
            previous reading.

    Returns:
        (q_meas, odo_next): the reading, and the dead-reckoned pose after it.
    """
    res = w["enc_res"]
    safe = ops.where(res > 0, res, 1.0)
    angles = ops.where(res > 0, ops.floor(q / safe + 0.5) * safe, q) + w["noise"] * z
    phi = angles[3:5]
    odo_next = arc_pose(odo, phi[0] - phi_prev[0], phi[1] - phi_prev[1], pf, ops)
    pose = ops.where(w["odometry"] > 0.5, odo_next, angles[0:3])
    return ops.stack(pose, angles[3:]), odo_next


def servo_function(config: Config, name: str) -> ca.Function:
    """servo_step as an SX Function name(q, v, u, w, h) -> (q_next, v_next), over a period of h
    seconds (the config's, or a jittered one: Jitter)."""
    layout = world_layout(config.m)
    q, v, u = ca.SX.sym("q", config.nq), ca.SX.sym("v", config.n_omega), ca.SX.sym("u", config.n_omega)
    w, h = ca.SX.sym("w", layout.size), ca.SX.sym("h")
    q_next, v_next = servo_step(q, v, u, layout.unpack(w), h, config.platform, CASADI)
    return ca.Function(name, [q, v, u, w, h], [q_next, v_next], ["q", "v", "u", "w", "h"], ["q_next", "v_next"])


def sense_function(config: Config, name: str) -> ca.Function:
    """sense as an SX Function name(q, z, odo, phi_prev, w) -> (q_meas, odo_next)."""
    layout = world_layout(config.m)
    q, z = ca.SX.sym("q", config.nq), ca.SX.sym("z", config.nq)
    odo, phi_prev = ca.SX.sym("odo", 3), ca.SX.sym("phi_prev", 2)
    w = ca.SX.sym("w", layout.size)
    q_meas, odo_next = sense(q, z, odo, phi_prev, layout.unpack(w), config.platform, CASADI)
    return ca.Function(name, [q, z, odo, phi_prev, w], [q_meas, odo_next],
                       ["q", "z", "odo", "phi_prev", "w"], ["q_meas", "odo_next"])


class Sensors:
    """A plant's sensors and delay line: readings of whatever moves the robot (this module's
    World, or the MuJoCo plant of pcvcc.physics), with the plant's encoders, noise, odometry,
    ages and dropouts on top.

    Args:
        config: the robot (at the run's rate).
        plant: the plant scenario.
        q0: the true initial configuration.
    """

    def __init__(self, config: Config, plant: PlantSpec, q0: np.ndarray):
        self.config, self.plant = config, plant
        self.w = world_layout(config.m).unpack(world_parameters(config, plant))
        q0 = np.asarray(q0, dtype=float)
        self.odo = q0[0:3].copy()   # odometry starts at the true pose, from the first wheel reading
        self.phi_prev = sense(q0, np.zeros(config.nq), self.odo, q0[3:5], self.w, config.platform)[0][3:5]
        self.normal = Normal(plant.seed)
        self.events = Random(plant.seed, EVENTS)
        self.ages = plant.ages
        self.ring: list[np.ndarray | None] = [None] * (self.ages[1] + 1)   # reading n in slot (n - 1) % size
        self.taken = 0
        self.last: tuple[np.ndarray, int] | None = None   # the reading delivered last and its number
        self.dropout_left = 0
        drop = plant.dropout
        self.dropout_next = self._interval() if drop else -1   # the period the next dropout starts in

    def _interval(self) -> int:
        """Periods from one dropout's start to the next: uniform in b + 1 .. 2N - b - 1 (mean N)."""
        drop = self.plant.dropout
        return self.events.integer(drop.periods[1] + 1, 2 * drop.every - drop.periods[1] - 1)

    def read(self, q: np.ndarray) -> tuple[np.ndarray, int, float]:
        """Take a reading of the true configuration q now and deliver one: (q_meas, seq, age).

        In period k (k = taken - 1) the sensor reads q (the noise generator draws one deviate per
        entry with noise, in q's order); then, from the events' stream, a dropout that starts now
        draws its length (a..b) and the interval to the next start, and a plant of varying age
        draws this period's (a..b of age_periods). The reading delivered is the one taken `age`
        periods ago (the first until then, never one older than the last delivered: a sensor does
        not go back in time); during a dropout the last delivered again. seq is the delivered
        reading's number (from 1); age its age now [periods] when the plant tells it
        (age_known), else -1 (the step's "unknown").
        """
        z = np.array([self.normal() if s > 0 else 0.0 for s in self.w["noise"]])
        q_meas, self.odo = sense(q, z, self.odo, self.phi_prev, self.w, self.config.platform)
        self.phi_prev = q_meas[3:5]
        period = self.taken
        self.taken += 1
        self.ring[(self.taken - 1) % len(self.ring)] = q_meas
        drop = self.plant.dropout
        if drop and period == self.dropout_next:
            self.dropout_left = self.events.integer(drop.periods[0], drop.periods[1])
            self.dropout_next += self._interval()
        missing = self.dropout_left > 0
        if missing:
            self.dropout_left -= 1
        lo, hi = self.ages
        age = self.events.integer(lo, hi) if hi > lo else lo
        number = max(self.taken - age, 1)
        if self.last is not None and (missing or number < self.last[1]):
            number = self.last[1]
            delivered = self.last[0]
        else:
            delivered = self.ring[(number - 1) % len(self.ring)]
        self.last = (delivered, number)
        return delivered, number, float(self.taken - number) if self.plant.age_known else -1.0



def jittered_period(h: float, jitter: float, stream: Random) -> float:
    """A period's true length, uniform in (1 +- jitter) h: one draw of the plant's jitter stream
    (the C world draws it the same way; the FMU backend's master steps at these instants)."""
    return h * (1.0 + jitter * (2.0 * stream.uniform() - 1.0))

class World:
    """One run's plant: the true state, the servos, the sensors and the delay line.

    The interface every world offers the backends: `q` (the true configuration), `t` (the true
    time now [s]), `read()`, `advance(u, h, periods)` and `truth(plant)`.

    With `period_jitter = f` each period's true duration is h (1 + f (2 u - 1)), u uniform in
    [0, 1) from the jitter stream, one draw per period; the servos' lag decay over it is the
    nominal one to the power of its share of h (exp(-h_k / tau) in the data's terms), computed
    here (math.pow, the C library's pow, as the C world).

    Args:
        config: the robot (at the run's rate).
        plant: the plant scenario.
        q0: the true initial configuration.
    """

    def __init__(self, config: Config, plant: PlantSpec, q0: np.ndarray):
        self.config, self.plant = config, plant
        self.sensors = Sensors(config, plant, q0)
        self.w = self.sensors.w
        self.q = np.array(q0, dtype=float)
        self.v = np.zeros(config.n_omega)
        self.periods = 0
        self.t = 0.0
        self.jitter = Random(plant.seed, JITTER) if plant.period_jitter > 0 else None

    def read(self) -> tuple[np.ndarray, int, float]:
        """A reading of the true state now, as the controller gets it (Sensors.read)."""
        return self.sensors.read(self.q)

    def advance(self, u: np.ndarray, h: float, periods: int = 1) -> None:
        """Hold the command u for `periods` control periods of h seconds (each jittered), period by
        period."""
        for _ in range(periods):
            self.periods += 1
            if self.jitter is None:
                self.q, self.v = servo_step(self.q, self.v, u, self.w, h, self.config.platform)
                self.t = self.periods * h
                continue
            h_k = jittered_period(h, self.plant.period_jitter, self.jitter)
            share = h_k / h
            w = dict(self.w, lag_half=np.array([math.pow(lag, share) for lag in self.w["lag_half"]]))
            self.q, self.v = servo_step(self.q, self.v, u, w, h_k, self.config.platform)
            self.t += h_k

    def truth(self, plant) -> tuple[np.ndarray, np.ndarray]:
        """Both hand points (6) and s_l (3) in the world, true [m]: the kinematic model's at the
        true q (`plant`: the Python plant's geometry, pcvcc.tasks.plant.Plant)."""
        return plant.measure(self.q), plant.mount_points(self.q)[0]
