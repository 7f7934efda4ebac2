"""Recording and playing over real DDS between separate processes: ``mns record`` records
another process's publishers (read back by independent readers), a recorder killed with
SIGKILL leaves a readable bag, SIGINT/SIGTERM finish it, and ``mns play`` publishes a bag
into this process in order, scaled by --rate, looped, with /clock."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import bag_publisher as episodes
import pytest
from helpers import (
    JOINT_RANGE,
    RETINA_RANGE,
    TIMEOUT_S,
    check_episode_dataset,
    serialize,
    wait_for,
)

from mns_ros.bags import mcap_salvage
from mns_ros.bags.reader import open_bag, read_messages

pytestmark = pytest.mark.graph

PUBLISHER = str(Path(__file__).with_name("bag_publisher.py"))
MNS = str(Path(sys.executable).with_name("mns"))


def start(processes, tmp_path, name, *args):
    log = open(tmp_path / f"{name}.log", "w")
    return processes(*args, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


def log_of(tmp_path, name):
    return (tmp_path / f"{name}.log").read_text()


def finish(proc, sig=signal.SIGINT, timeout=30.0) -> int:
    os.kill(proc.pid, sig)
    return proc.wait(timeout=timeout)


def record_episodes(processes, tmp_path, *topics, grasps=3, steps=4, storage="mcap", clock=False):
    bag = tmp_path / "bag"
    options = [t for t in topics if t.startswith("--")]
    topics = [t for t in topics if not t.startswith("--")]
    named = ["--topics", *topics] if topics else []
    named += options
    rec = start(
        processes,
        tmp_path,
        "record",
        MNS,
        "record",
        "-o",
        str(bag),
        "--flush-interval",
        "0.2",
        "--storage",
        storage,
        *named,
    )
    waits = ["--wait-for", *topics] if topics else []
    pub = start(
        processes,
        tmp_path,
        "publisher",
        sys.executable,
        PUBLISHER,
        "episodes",
        "--grasps",
        str(grasps),
        "--steps",
        str(steps),
        *waits,
        *(["--clock"] if clock else []),
    )
    assert pub.wait(timeout=TIMEOUT_S) == 0, log_of(tmp_path, "publisher")
    assert "done" in log_of(tmp_path, "publisher")
    return bag, rec


# --- recording ---------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore::DeprecationWarning:mcap_ros2")
def test_record_other_processes_and_read_back_independently(processes, tmp_path, mns):
    from mcap_ros2.reader import read_ros2_messages
    from rosbags.highlevel import AnyReader

    bag, rec = record_episodes(processes, tmp_path)
    assert finish(rec) == 0, log_of(tmp_path, "record")
    assert (bag / "metadata.yaml").is_file()
    sent = episodes.episode_messages(3, 4)
    counts = {}
    for topic, _ in sent:
        counts[topic] = counts.get(topic, 0) + 1

    with AnyReader([bag]) as reader:
        got = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        qos = {c.topic: c.ext.offered_qos_profiles[0].reliability.name for c in reader.connections}
        events = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/mns/grasp_event"
        ]
    reliable = {t: n for t, n in counts.items() if t != "/test/sensor"}
    assert {t: got[t] for t in reliable} == reliable  # every reliable message, once
    assert 1 <= got["/test/sensor"] <= counts["/test/sensor"]
    assert types == {
        "/mns/grasp_event": "mns_msgs/msg/GraspEvent",
        "/joint_states": "sensor_msgs/msg/JointState",
        "/stsp/input": "mns_msgs/msg/Keypoints",
        "/test/sensor": "std_msgs/msg/String",
    }
    assert qos["/test/sensor"] == "BEST_EFFORT" and qos["/stsp/input"] == "RELIABLE"
    assert [(e.phase, e.sequence_id, e.success) for e in events] == [
        (0, 1, False),
        (1, 1, True),
        (0, 2, False),
        (1, 2, False),
        (0, 3, False),
        (1, 3, True),
    ]

    decoded = [
        m for m in read_ros2_messages(str(bag / "bag.mcap")) if m.channel.topic == "/stsp/input"
    ]
    assert len(decoded) == 3 * 4 * 4
    first = decoded[0].ros_msg
    assert (first.sequence_id, first.step, first.perspective) == (1, 0, 0)
    assert list(first.retina) == pytest.approx(episodes.retina(1, 0, 0), abs=1e-6)

    info = mns("bag", "info", str(bag), "--json")
    assert info.returncode == 0, info.stderr
    grasps = json.loads(info.stdout)["grasps"]
    assert [(g["grasp"], g["complete"], g["steps"]) for g in grasps] == [
        ("power", True, 4),
        ("side", True, 4),
        ("precision", True, 4),
    ]


def test_recorded_grasps_make_the_dataset_that_was_published(processes, tmp_path):

    from mns_ros.bags.dataset import dataset_from_bags

    bag, rec = record_episodes(
        processes, tmp_path, "/mns/grasp_event", "/joint_states", "/stsp/input", grasps=4, steps=5
    )
    assert finish(rec) == 0
    assert set(open_bag(bag).topics) == {"/mns/grasp_event", "/joint_states", "/stsp/input"}
    ds = dataset_from_bags([bag], episodes.JOINTS, JOINT_RANGE, RETINA_RANGE)
    check_episode_dataset(ds, 4, 5)


def test_sqlite3_recording_finished_by_sigterm(processes, tmp_path):
    from rosbags.highlevel import AnyReader

    bag, rec = record_episodes(
        processes, tmp_path, "/mns/grasp_event", "/stsp/input", grasps=2, steps=3, storage="sqlite3"
    )
    assert finish(rec, signal.SIGTERM) == 0, log_of(tmp_path, "record")
    assert sorted(p.name for p in bag.iterdir()) == ["bag.db3", "metadata.yaml"]
    with AnyReader([bag]) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {
            "/mns/grasp_event": 4,
            "/stsp/input": 2 * 3 * 4,
        }


def test_record_with_sim_time_stamps_by_clock(processes, tmp_path):
    bag, rec = record_episodes(processes, tmp_path, "--use-sim-time", grasps=1, steps=3, clock=True)
    assert finish(rec) == 0, log_of(tmp_path, "record")
    stamps = [m.timestamp for m in open_bag(bag).raw()]
    # simulation time (about 1 s, from the publisher's /clock), not the wall clock (~1.7e18 ns)
    assert len(stamps) >= 2 + 3 * 6 and max(stamps) < 10 * 10**9
    assert max(stamps) >= 10**9


def _messages_on_disk(bag: Path, storage: str) -> int:
    if storage == "mcap":
        f = bag / "bag.mcap"
        return mcap_salvage.scan(f).message_count if f.exists() else 0
    try:
        with sqlite3.connect(f"file:{bag / 'bag.db3'}?mode=ro", uri=True) as conn:
            return conn.execute("SELECT count(*) FROM messages").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_recorder_killed_with_sigkill_leaves_a_readable_bag(processes, tmp_path, mns, storage):
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "bag"
    start(processes, tmp_path, "stream", sys.executable, PUBLISHER, "stream", "--rate", "200")
    rec = start(
        processes,
        tmp_path,
        "record",
        MNS,
        "record",
        "-o",
        str(bag),
        "-s",
        storage,
        "--flush-interval",
        "0.2",
    )
    assert wait_for(lambda: _messages_on_disk(bag, storage) >= 40), log_of(tmp_path, "record")
    rec.send_signal(signal.SIGKILL)
    rec.wait(timeout=10)
    assert not (bag / "metadata.yaml").exists()

    opened = open_bag(bag)
    assert not opened.finished and opened.message_count >= 40
    values = [int(m.message.position[0]) for m in read_messages(opened)]
    assert values == list(range(values[0], values[0] + len(values)))  # no gap, no repeat

    info = mns("bag", "info", str(bag))
    assert info.returncode == 0 and "unfinished recording" in info.stdout, info.stderr
    out = mns("bag", "recover", str(bag), "-o", str(tmp_path / "fixed"))
    assert out.returncode == 0, out.stderr
    with AnyReader([tmp_path / "fixed"]) as reader:
        assert sum(c.msgcount for c in reader.connections) == len(values)


def test_record_errors(processes, tmp_path, mns):
    (tmp_path / "exists").mkdir()
    out = mns("record", "-o", str(tmp_path / "exists"), "--duration", "1")
    assert out.returncode == 2 and "exists already" in out.stderr and "Traceback" not in out.stderr
    out = mns("record", "--storage", "sqlite3", "--compression", "zstd", "-o", str(tmp_path / "b"))
    assert out.returncode == 2 and "--compression zstd needs --storage mcap" in out.stderr
    # --duration ends a recording by itself, with a finished (here empty) bag
    out = mns("record", "-o", str(tmp_path / "empty"), "--topics", "/nothing", "--duration", "0.5")
    assert out.returncode == 0, out.stderr
    assert open_bag(tmp_path / "empty").finished
    # a named topic whose type is not installed where the recorder runs (here: mns_msgs
    # shadowed for the recorder process only)
    shadow = tmp_path / "shadow" / "mns_msgs"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text("raise ImportError('mns_msgs hidden for this test')\n")
    start(
        processes,
        tmp_path,
        "events",
        sys.executable,
        "-m",
        "mns_ros.ros.sample_publisher",
        "mns_msgs/msg/GraspEvent",
        "/test/events",
    )
    out = subprocess.run(
        [
            MNS,
            "record",
            "-o",
            str(tmp_path / "hidden"),
            "--topics",
            "/test/events",
            "--duration",
            "60",
        ],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        env={**os.environ, "PYTHONPATH": str(shadow.parent)},
    )
    assert out.returncode == 2, (out.stdout, out.stderr)
    [line] = out.stderr.strip().splitlines()
    assert "cannot record '/test/events'" in line and "mns_msgs" in line
    assert open_bag(tmp_path / "hidden").finished


# --- playing -----------------------------------------------------------------------------


def write_play_bag(path: Path, n: int = 12, spacing_ms: int = 50):
    """Events on /mns/grasp_event and joint states on /joint_states, alternating."""
    from mns_msgs.msg import GraspEvent
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )
    from sensor_msgs.msg import JointState

    from mns_ros.bags.writer import BagWriter

    inf = QosTime(9223372036, 854775807)
    best_effort = Qos(
        QosHistory.UNKNOWN,
        0,
        QosReliability.BEST_EFFORT,
        QosDurability.VOLATILE,
        inf,
        inf,
        QosLiveliness.AUTOMATIC,
        inf,
        False,
    )
    latched = best_effort._replace(
        reliability=QosReliability.RELIABLE, durability=QosDurability.TRANSIENT_LOCAL
    )
    with BagWriter(path) as w:
        w.add_topic("/mns/grasp_event", "mns_msgs/msg/GraspEvent")
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        w.add_topic("/test/best_effort", "sensor_msgs/msg/JointState", [best_effort])
        w.add_topic("/test/latched", "sensor_msgs/msg/JointState", [latched])
        t0 = 5_000_000_000
        for i in range(n):
            t = t0 + i * spacing_ms * 1_000_000
            if i % 2:
                w.write("/joint_states", t, serialize(JointState(name=["a"], position=[float(i)])))
            else:
                w.write("/mns/grasp_event", t, serialize(GraspEvent(sequence_id=i)))
        w.write("/test/best_effort", t0, serialize(JointState(name=["b"])))
        w.write("/test/latched", t0, serialize(JointState(name=["c"])))
    return [
        (("/joint_states", float(i)) if i % 2 else ("/mns/grasp_event", i)) for i in range(n)
    ], (n - 1) * spacing_ms / 1000.0


def subscribe(node, received):
    from mns_msgs.msg import GraspEvent
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    # (publication time stamped by the player's middleware, topic, content key)
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(
        GraspEvent,
        "/mns/grasp_event",
        lambda m, info: received.append(
            (info["source_timestamp"] / 1e9, "/mns/grasp_event", m.sequence_id)
        ),
        qos,
    )
    node.create_subscription(
        JointState,
        "/joint_states",
        lambda m, info: received.append(
            (info["source_timestamp"] / 1e9, "/joint_states", m.position[0])
        ),
        qos,
    )


def test_play_publishes_in_order_with_scaled_timing_qos_and_clock(processes, tmp_path, ros_node):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    keys, span = write_play_bag(tmp_path / "bag")
    received, clock = [], []
    subscribe(ros_node, received)
    ros_node.create_subscription(
        Clock,
        "/clock",
        lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec),
        QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT),
    )
    rate = 0.5
    player = start(
        processes,
        tmp_path,
        "play",
        MNS,
        "play",
        str(tmp_path / "bag"),
        "--rate",
        str(rate),
        "--clock",
        "50",
        "--topics",
        "/mns/grasp_event",
        "/joint_states",
        "/test/best_effort",
        "/test/latched",
        "--wait-for-subscribers",
    )
    # subscribers for the two QoS probes, so that the player starts
    offered = {}
    for topic in ("/test/best_effort", "/test/latched"):
        ros_node.create_subscription(
            JointState,
            topic,
            lambda m: None,
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
        )
    assert wait_for(
        lambda: all(
            ros_node.get_publishers_info_by_topic(t) for t in ("/test/best_effort", "/test/latched")
        ),
        node=ros_node,
    )
    for topic in ("/test/best_effort", "/test/latched"):
        offered[topic] = ros_node.get_publishers_info_by_topic(topic)[0].qos_profile
    assert wait_for(lambda: len(received) >= len(keys), node=ros_node), log_of(tmp_path, "play")
    assert player.wait(timeout=TIMEOUT_S) == 0, log_of(tmp_path, "play")
    wait_for(lambda: False, timeout=0.2, node=ros_node)  # let late /clock ticks in

    assert [(topic, key) for _, topic, key in received] == keys  # all, in bag order
    published_over = received[-1][0] - received[0][0]
    assert published_over >= 0.9 * span / rate  # never ahead of schedule
    assert offered["/test/best_effort"].reliability == ReliabilityPolicy.BEST_EFFORT
    assert offered["/test/latched"].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert len(clock) >= 3 and clock == sorted(clock)
    assert 5_000_000_000 <= clock[0] and clock[-1] <= 5_000_000_000 + span * 1e9 + 0.1e9
    assert f"published {len(keys) + 2} messages" in log_of(tmp_path, "play")


def test_play_loop_repeats_the_bag_until_stopped(processes, tmp_path, ros_node):
    keys, _ = write_play_bag(tmp_path / "bag", n=6, spacing_ms=20)
    received = []
    subscribe(ros_node, received)
    player = start(
        processes,
        tmp_path,
        "play",
        MNS,
        "play",
        str(tmp_path / "bag"),
        "--loop",
        "--rate",
        "4",
        "--topics",
        "/mns/grasp_event",
        "/joint_states",
        "--wait-for-subscribers",
    )
    assert wait_for(lambda: len(received) >= 2 * len(keys) + 3, node=ros_node), log_of(
        tmp_path, "play"
    )
    assert finish(player) == 0, log_of(tmp_path, "play")
    got = [(topic, key) for _, topic, key in received]
    repeated = (keys * (len(got) // len(keys) + 1))[: len(got)]
    assert got == repeated


def test_play_errors(tmp_path, mns):
    write_play_bag(tmp_path / "bag", n=2)
    out = mns("play", str(tmp_path / "bag"), "--topics", "/nope")
    assert out.returncode == 2 and "has no topic '/nope'" in out.stderr
    out = mns("play", str(tmp_path / "bag"), "--rate", "0")
    assert out.returncode == 2 and "expected a positive number" in out.stderr
    out = mns("play", str(tmp_path / "missing"))
    assert out.returncode == 2 and "does not exist" in out.stderr
