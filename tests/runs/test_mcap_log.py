"""`pcvcc run --log mcap`: run.mcap read back with the mcap reader and decoded with
mcap-ros2-support: every message decodes, the topics and counts are the documented ones
(pcvcc.runs.mcap_log), timestamps are simulation time, the joint positions equal log.npz's."""

from __future__ import annotations

import numpy as np
import pytest

from pcvcc.runs.mcap_log import TOPICS, expected_counts, joint_names
from pcvcc.tasks.log import RunLog


@pytest.fixture(scope="module")
def mcap_run(tmp_path_factory, c_model):
    from pcvcc.cli import main

    out = tmp_path_factory.mktemp("mcap")
    assert main(["run", "ok-straight", "--backend", "c", "--plant", "delay1-lag5-noise", "--no-plots",
                 "--log", "mcap", "--out", str(out)]) == 0
    folder = out / "sim" / "ok-straight-pcvcc-c-delay1-lag5-noise"
    return folder / "run.mcap", RunLog.read(folder / "log.npz")


def test_every_message_decodes_with_the_documented_topics_and_counts(mcap_run):
    from mcap_ros2.reader import read_ros2_messages

    path, log = mcap_run
    counts = dict.fromkeys(TOPICS, 0)
    kinds = {}
    for msg in read_ros2_messages(str(path)):
        counts[msg.channel.topic] += 1
        kinds[msg.channel.topic] = msg.schema.name
        assert msg.log_time_ns == msg.ros_msg.header.stamp.sec * 10 ** 9 + msg.ros_msg.header.stamp.nanosec
    assert counts == expected_counts(log)
    assert counts["/joints/state"] == len(log.data) and counts["/diagnostics"] >= 1
    assert kinds["/joints/state"] == "sensor_msgs/msg/JointState"
    assert kinds["/platform/odom"] == "nav_msgs/msg/Odometry"
    assert kinds["/hand_left/target"] == kinds["/hand_right/position"] == "geometry_msgs/msg/PointStamped"
    assert kinds["/diagnostics"] == "diagnostic_msgs/msg/DiagnosticArray"


def test_joint_positions_and_times_equal_the_log(mcap_run):
    from mcap_ros2.reader import read_ros2_messages

    path, log = mcap_run
    rows, times = [], []
    for msg in read_ros2_messages(str(path), topics=["/joints/state"]):
        assert list(msg.ros_msg.name) == joint_names(log.m)
        rows.append(list(msg.ros_msg.position))
        times.append(msg.log_time_ns)
    first = log.columns.index("phi_l")
    np.testing.assert_array_equal(np.array(rows), log.data[:, first:first + 2 + 2 * log.m])
    np.testing.assert_array_equal(np.array(times), np.round(log.col("t") * 1e9).astype(np.int64))
