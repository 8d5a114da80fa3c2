"""A run's log as MCAP with ROS 2 schemas (`pcvcc run --log mcap`: run.mcap beside log.npz), for
Foxglove, PlotJuggler and the other robotics viewers. Written by the `mcap` and
`mcap-ros2-support` packages; every timestamp is the simulation time of the row (t = k h from 0).

Topics, one message per log row unless said (what each holds is what log.npz holds):
  /joints/state      sensor_msgs/msg/JointState: name = the wheels' and arm joints' names,
                     position = their true angles [rad] (q without the platform pose)
  /joints/command    sensor_msgs/msg/JointState: the same names, velocity = the step's command
                     omega [rad/s]
  /platform/odom     nav_msgs/msg/Odometry: the platform's true pose (x_sp, y_sp, heading mu as
                     a quaternion about z), frame "world", child "base"
  /hand_left/target, /hand_right/target       geometry_msgs/msg/PointStamped: r_p of each hand [m]
  /hand_left/position, /hand_right/position   geometry_msgs/msg/PointStamped: each hand's true r [m]
  /diagnostics       diagnostic_msgs/msg/DiagnosticArray: at the first row and at each row where
                     the fault code changes, one status "pcvcc/faults" (level OK, WARN for a
                     fault that does not stop the robot, ERROR for one that does), its message
                     the faults in words, values fault = the code
The log holds no readings nor estimates, so none is written.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pcvcc.controller.faults import FAULT_BITS, FAULT_WORDS, STOPPING_FAULTS
from pcvcc.files import atomic_path
from pcvcc.runs.ros2_schemas import msgdef
from pcvcc.tasks.log import RunLog

HANDS = ("left", "right")
TOPICS = ("/joints/state", "/joints/command", "/platform/odom", "/hand_left/target", "/hand_left/position",
          "/hand_right/target", "/hand_right/position", "/diagnostics")


def joint_names(m: int) -> list[str]:
    """The names of the controlled joints, in omega's order."""
    return ["phi_l", "phi_r"] + [f"theta_l[{i + 1}]" for i in range(m)] + [f"theta_r[{i + 1}]" for i in range(m)]


def _header(t: float, frame: str = "world") -> dict:
    ns = int(round(t * 1e9))
    return {"stamp": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}, "frame_id": frame}


def _point(t: float, p) -> dict:
    return {"header": _header(t), "point": {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}}


def _odometry(t: float, x: float, y: float, mu: float) -> dict:
    zero6 = [0.0] * 36
    return {"header": _header(t), "child_frame_id": "base",
            "pose": {"pose": {"position": {"x": x, "y": y, "z": 0.0},
                              "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(mu / 2), "w": math.cos(mu / 2)}},
                     "covariance": zero6},
            "twist": {"twist": {"linear": {"x": 0.0, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": 0.0}},
                      "covariance": zero6}}


def fault_text(code: int) -> str:
    named = [FAULT_WORDS[name] for name, bit in FAULT_BITS.items() if code & bit]
    return ", ".join(named) if named else "healthy"


def _diagnostics(t: float, code: int) -> dict:
    level = 0 if code == 0 else 2 if code & STOPPING_FAULTS else 1
    return {"header": _header(t), "status": [{"level": level, "name": "pcvcc/faults",
                                              "message": fault_text(code), "hardware_id": "pcvcc",
                                              "values": [{"key": "fault", "value": str(code)}]}]}


def write_mcap(log: RunLog, path: Path) -> dict[str, int]:
    """Write `log` as MCAP to `path` (atomically). Returns the messages written per topic."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    m = log.m
    names = joint_names(m)
    t = log.col("t")
    first = log.columns.index("x_sp")
    q = log.data[:, first:first + 5 + 2 * m]
    omega, r, r_p = log.block("omega"), log.block("r"), log.block("r_p")
    fault = log.col("fault").astype(int)
    counts = dict.fromkeys(TOPICS, 0)
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        writer = Writer(fh, compression=CompressionType.NONE)
        schema = {k: writer.register_msgdef(k, msgdef(k)) for k in
                  ("sensor_msgs/msg/JointState", "nav_msgs/msg/Odometry", "geometry_msgs/msg/PointStamped",
                   "diagnostic_msgs/msg/DiagnosticArray")}

        def put(topic: str, kind: str, message: dict, time: float) -> None:
            ns = int(round(time * 1e9))
            writer.write_message(topic, schema[kind], message, log_time=ns, publish_time=ns)
            counts[topic] += 1

        for k in range(len(t)):
            tk = float(t[k])
            put("/joints/state", "sensor_msgs/msg/JointState",
                {"header": _header(tk), "name": names, "position": [float(x) for x in q[k, 3:]], "velocity": [],
                 "effort": []}, tk)
            put("/joints/command", "sensor_msgs/msg/JointState",
                {"header": _header(tk), "name": names, "position": [], "velocity": [float(x) for x in omega[k]],
                 "effort": []}, tk)
            put("/platform/odom", "nav_msgs/msg/Odometry", _odometry(tk, float(q[k, 0]), float(q[k, 1]),
                                                                      float(q[k, 2])), tk)
            for i, hand in enumerate(HANDS):
                put(f"/hand_{hand}/target", "geometry_msgs/msg/PointStamped", _point(tk, r_p[k, 3 * i:3 * i + 3]), tk)
                put(f"/hand_{hand}/position", "geometry_msgs/msg/PointStamped", _point(tk, r[k, 3 * i:3 * i + 3]), tk)
            if k == 0 or fault[k] != fault[k - 1]:
                put("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", _diagnostics(tk, int(fault[k])), tk)
        writer.finish()
    return counts


def expected_counts(log: RunLog) -> dict[str, int]:
    """The messages per topic write_mcap writes for `log` (the documented rule)."""
    rows = len(log.data)
    fault = log.col("fault").astype(int)
    changes = 1 + int(np.count_nonzero(np.diff(fault))) if rows else 0
    return {topic: (changes if topic == "/diagnostics" else rows) for topic in TOPICS}
