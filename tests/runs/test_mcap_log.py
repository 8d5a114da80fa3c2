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


def _decoded(path, topics=None):
    """(schema, channel, message, decoded) of every message: the mcap reader, mcap-ros2-support's decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as fh:
        yield from make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=topics)


def test_every_message_decodes_with_the_documented_topics_and_counts(mcap_run):
    path, log = mcap_run
    counts = dict.fromkeys(TOPICS, 0)
    kinds = {}
    for schema, channel, message, decoded in _decoded(path):
        counts[channel.topic] += 1
        kinds[channel.topic] = schema.name
        assert message.log_time == decoded.header.stamp.sec * 10 ** 9 + decoded.header.stamp.nanosec
    assert counts == expected_counts(log)
    assert counts["/joints/state"] == len(log.data) and counts["/diagnostics"] >= 1
    assert kinds["/joints/state"] == "sensor_msgs/msg/JointState"
    assert kinds["/platform/odom"] == "nav_msgs/msg/Odometry"
    assert kinds["/hand_left/target"] == kinds["/hand_right/position"] == "geometry_msgs/msg/PointStamped"
    assert kinds["/diagnostics"] == "diagnostic_msgs/msg/DiagnosticArray"


def test_joint_positions_and_times_equal_the_log(mcap_run):
    path, log = mcap_run
    rows, times = [], []
    for _, _, message, decoded in _decoded(path, topics=["/joints/state"]):
        assert list(decoded.name) == joint_names(log.m)
        rows.append(list(decoded.position))
        times.append(message.log_time)
    first = log.columns.index("phi_l")
    np.testing.assert_array_equal(np.array(rows), log.data[:, first:first + 2 + 2 * log.m])
    np.testing.assert_array_equal(np.array(times), np.round(log.col("t") * 1e9).astype(np.int64))
