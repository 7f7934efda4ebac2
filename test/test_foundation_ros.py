"""Real ROS 2 traffic between separate processes for every mns_msgs type, and the
``mns topic`` verbs against a publisher in another process."""

from __future__ import annotations

import re
import sys
import time

import pytest

from mns_ros.ros.samples import MNS_MSG_TYPES, same_message, sample_message

pytestmark = pytest.mark.graph

DISCOVERY_TIMEOUT_S = 20.0


def wait_for(condition, timeout, node=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        if node is not None:
            node.executor_for_test.spin_once(timeout_sec=0.02)
        else:
            time.sleep(0.02)
    return condition()


def start_publisher(processes, type_name, topic, rate=20.0):
    return processes(
        sys.executable, "-m", "mns_ros.ros.sample_publisher", type_name, topic, str(rate)
    )


def test_msgs_import_and_constants():
    from mns_msgs.msg import GraspEvent, Keypoints, Recognition, SparseCode

    assert SparseCode.AREA_F5 == "F5" and SparseCode.AREA_STSP == "STSp"
    assert (GraspEvent.GRASP_POWER, GraspEvent.GRASP_SIDE, GraspEvent.GRASP_PRECISION) == (0, 1, 2)
    assert Keypoints.N_POINTS * 2 == Keypoints.N_RETINA == 40
    assert Recognition.SOURCE_MIRROR == "mirror"


@pytest.mark.parametrize("type_name", MNS_MSG_TYPES)
def test_type_crosses_processes(type_name, processes, ros_node):
    """A message published by another process arrives here unchanged, field by field."""
    from mns_ros.ros.introspect import import_type
    from mns_ros.ros.waits import subscription_qos

    topic = "/test/" + type_name.rsplit("/", 1)[1].lower()
    child = start_publisher(processes, type_name, topic)
    assert wait_for(lambda: ros_node.count_publishers(topic) > 0, DISCOVERY_TIMEOUT_S), (
        "publisher process was not discovered"
    )
    got = []
    ros_node.create_subscription(
        import_type(type_name), topic, got.append, subscription_qos(ros_node, topic)
    )
    assert wait_for(lambda: len(got) >= 3, DISCOVERY_TIMEOUT_S, ros_node), "no messages arrived"
    assert child.poll() is None
    assert all(same_message(m, sample_message(type_name)) for m in got)
    # and not trivially: a changed field is seen as a difference
    other = sample_message(type_name)
    other.header.frame_id = "elsewhere"
    assert not same_message(got[0], other)


def test_mns_topic_echo_once_prints_other_process_message(processes, mns):
    start_publisher(processes, "mns_msgs/msg/GraspEvent", "/test/echo_event")
    out = mns("topic", "echo", "/test/echo_event", "--once", "--timeout", "30")
    assert out.returncode == 0, out.stderr
    doc = out.stdout
    assert doc.count("---") == 1
    # values of the sample GraspEvent, in ros2cli's YAML layout
    for line in (
        "phase: 1",
        "grasp: 2",
        "actor: 1",
        "perspective: 270",
        "sequence_id: 7",
        "steps: 21",
        "success: true",
        "  frame_id: world",
        "    nanosec: 345000000",
    ):
        assert re.search(rf"^{re.escape(line)}$", doc, re.M), f"missing '{line}' in:\n{doc}"


def test_mns_topic_echo_count_and_arrays(processes, mns):
    start_publisher(processes, "mns_msgs/msg/SparseCode", "/test/echo_code")
    out = mns("topic", "echo", "/test/echo_code", "--count", "3", "--no-arr", "--timeout", "30")
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("---\n") == 3
    assert "active: '<sequence type: uint16, length: 3>'" in out.stdout  # as ros2cli
    out = mns("topic", "echo", "/test/echo_code", "--once", "--timeout", "30")
    assert "active:\n- 5\n- 17\n- 200\n" in out.stdout
    assert "- '...'" in out.stdout  # 256 activations cut at 128


def test_mns_topic_echo_standard_type(processes, mns, tmp_path):
    """Standard types resolve from the graph too (sensor_msgs/JointState from `mns topic pub`)."""
    processes(
        sys.executable,
        "-m",
        "mns_ros",
        "topic",
        "pub",
        "/test/joints",
        "sensor_msgs/msg/JointState",
        "{name: [shoulder_pitch], position: [0.5]}",
        "-r",
        "20",
    )
    out = mns("topic", "echo", "/test/joints", "--once", "--timeout", "30")
    assert out.returncode == 0, out.stderr
    assert "name:\n- shoulder_pitch\nposition:\n- 0.5\n" in out.stdout


def test_mns_topic_list_and_hz(processes, mns):
    start_publisher(processes, "mns_msgs/msg/Recognition", "/test/hz_recognition", rate=20.0)
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while True:  # poll: discovery may take a few seconds
        out = mns("topic", "list", "-t", "--spin-time", "0.5")
        if (
            "/test/hz_recognition [mns_msgs/msg/Recognition]" in out.stdout
            or time.monotonic() > deadline
        ):
            break
    assert "/test/hz_recognition [mns_msgs/msg/Recognition]" in out.stdout, out.stdout
    out = mns("topic", "hz", "/test/hz_recognition", "--duration", "3.5", "--timeout", "30")
    assert out.returncode == 0, out.stderr
    rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", out.stdout)]
    assert rates, out.stdout
    # a 20 Hz publisher: the rate is right to within a factor of two (not a timing test)
    assert 10.0 < rates[-1] < 40.0, out.stdout
    assert re.search(r"min: [0-9.]+s max: [0-9.]+s std dev: [0-9.]+s window: \d+", out.stdout)


def test_bad_invocations_fail_in_one_line(mns):
    out = mns("topic", "echo", "/nope", "--once", "--timeout", "2")
    assert out.returncode != 0
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "/nope" in lines[0], out.stderr
    for args in (
        ("topic", "echo"),
        ("topic", "echo", "/x", "--count", "0"),
        ("nosuchverb",),
        ("topic", "echo", "/x", "no_such_pkg/msg/Foo", "--timeout", "1"),
        ("topic", "pub", "/x", "std_msgs/msg/String", "{nofield: 1}", "--once"),
    ):
        out = mns(*args)
        assert out.returncode == 2, (args, out)
        assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1, (
            args,
            out.stderr,
        )


def test_help_and_version(mns):
    import mns_ros

    out = mns("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"mns {mns_ros.__version__}"
    out = mns("--help")
    assert out.returncode == 0 and "topic" in out.stdout
    out = mns("topic", "--help")
    assert all(v in out.stdout for v in ("list", "echo", "hz", "info", "pub"))
