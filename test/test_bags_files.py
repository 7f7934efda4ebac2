"""Bag files without DDS: the writer's output read by independent readers, unfinished
and damaged bags, recovery, grasp pairing, GraspEvent-delimited sequences and the
bag -> GraspDataset extraction; and the `mns bag` verbs on such bags."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import bag_publisher as episodes
import pytest
import yaml
from helpers import JOINT_RANGE, RETINA_RANGE, check_episode_dataset, serialize

from mns_ros.bags.dataset import dataset_from_bags
from mns_ros.bags.grasps import grasp_sequences, grasps
from mns_ros.bags.reader import BagError, open_bag, read_messages, read_raw
from mns_ros.bags.writer import BagWriter
from mns_ros.body import PERSPECTIVES
from mns_ros.data.dataset import GraspDataset
from mns_ros.ros.introspect import type_string
from mns_ros.ros.samples import same_message

pytestmark = pytest.mark.unit


def write_bag(path: Path, items, storage: str = "mcap", finish: bool = True, flush_every: int = 0):
    """items: (topic, timestamp ns, message). ``finish=False`` leaves the bag as a killed
    recorder would (flushed chunks only, no footer, no metadata.yaml)."""
    w = BagWriter(path, storage=storage).open()
    for i, (topic, t, msg) in enumerate(items):
        if topic not in w.connections:
            w.add_topic(topic, type_string(type(msg)))
        w.write(topic, t, serialize(msg))
        if flush_every and (i + 1) % flush_every == 0:
            w.flush()
    if finish:
        w.close()
    else:
        w._writer.storage.bio.close() if storage == "mcap" else w._writer.storage.conn.close()
    return path


def episode_items(grasps: int = 3, steps: int = 4):
    """The test publisher's episode, stamped 1 ms apart in publishing order."""
    return [
        (topic, 10_000_000_000 + i * 1_000_000, msg)
        for i, (topic, msg) in enumerate(episodes.episode_messages(grasps, steps))
    ]


# --- what the writer produces ----------------------------------------------------------


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_written_bag_reads_back_with_rosbags_anyreader(tmp_path, storage):
    from rosbags.highlevel import AnyReader

    items = episode_items()
    write_bag(tmp_path / "bag", items, storage)
    with AnyReader([tmp_path / "bag"]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        events = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/mns/grasp_event"
        ]
    expected = {}
    for topic, _, _msg in items:
        expected[topic] = expected.get(topic, 0) + 1
    assert counts == expected
    assert types["/stsp/input"] == "mns_msgs/msg/Keypoints"
    assert types["/joint_states"] == "sensor_msgs/msg/JointState"
    assert [(e.phase, e.sequence_id, e.grasp) for e in events] == [
        (0, 1, 0),
        (1, 1, 0),
        (0, 2, 1),
        (1, 2, 1),
        (0, 3, 2),
        (1, 3, 2),
    ]


@pytest.mark.filterwarnings("ignore::DeprecationWarning:mcap_ros2")
def test_written_mcap_reads_back_with_mcap_ros2(tmp_path):
    from mcap_ros2.reader import read_ros2_messages

    items = episode_items(grasps=1, steps=3)
    write_bag(tmp_path / "bag", items)
    got = [
        (m.channel.topic, m.schema.name, m.log_time_ns, m.ros_msg)
        for m in read_ros2_messages(str(tmp_path / "bag" / "bag.mcap"))
    ]
    assert [(g[0], g[2]) for g in got] == [(t, ts) for t, ts, _ in items]
    kp = next(g for g in got if g[1] == "mns_msgs/msg/Keypoints")[3]
    assert kp.perspective == 0 and list(kp.retina) == pytest.approx(
        episodes.retina(1, 0, 0), abs=1e-6
    )


def test_metadata_is_version_8_as_humble_and_jazzy_parse_it(tmp_path):
    write_bag(tmp_path / "bag", episode_items(grasps=1, steps=1))
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"
    ]
    assert meta["version"] == 8 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["bag.mcap"]
    assert isinstance(meta["custom_data"], dict)  # a map, never null
    topic = meta["topics_with_message_count"][0]["topic_metadata"]
    assert topic["type_description_hash"].startswith("RIHS01_")
    assert isinstance(topic["offered_qos_profiles"], str)  # v8: a YAML string, not a list


def test_read_messages_gives_rclpy_messages_in_time_order(tmp_path):
    from mns_msgs.msg import Keypoints

    items = episode_items(grasps=2, steps=2)
    write_bag(tmp_path / "bag", items)
    got = list(read_messages(tmp_path / "bag", ["/stsp/input", "/mns/grasp_event"]))
    want = [(t, ts) for t, ts, _ in items if t in ("/stsp/input", "/mns/grasp_event")]
    assert [(m.topic, m.timestamp) for m in got] == want
    kps = [m.message for m in got if m.topic == "/stsp/input"]
    assert all(isinstance(k, Keypoints) for k in kps)
    assert [k.perspective for k in kps[:4]] == list(PERSPECTIVES)
    with pytest.raises(BagError, match="has no topic '/nope'"):
        list(read_messages(tmp_path / "bag", ["/nope"]))


def test_zstd_chunks_read_back_finished_and_unfinished(tmp_path):
    from rosbags.highlevel import AnyReader

    items = episode_items(grasps=2, steps=3)
    for finish in (True, False):
        path = tmp_path / f"bag{finish}"
        w = BagWriter(path, compression="zstd").open()
        for topic, t, msg in items:
            if topic not in w.connections:
                w.add_topic(topic, type_string(type(msg)))
            w.write(topic, t, serialize(msg))
        if finish:
            w.close()
            with AnyReader([path]) as reader:
                assert sum(c.msgcount for c in reader.connections) == len(items)
        else:
            w.flush()
            w._writer.storage.bio.close()
        assert b"zstd" in (path / path.name).with_suffix(".mcap").read_bytes()[:4096]
        assert [m.timestamp for m in read_raw(path)] == [ts for _, ts, _ in items]
    with pytest.raises(ValueError, match="mcap storage only"):
        BagWriter(tmp_path / "x", storage="sqlite3", compression="zstd")


def test_playback_schedule_divides_recorded_offsets_by_the_rate():
    from mns_ros.bags.player import schedule

    stamps = [5_000_000_000, 5_000_000_000, 5_500_000_000, 7_000_000_000]
    assert schedule(stamps, 5_000_000_000, 1.0) == [0.0, 0.0, 0.5, 2.0]
    assert schedule(stamps, 5_000_000_000, 4.0) == [0.0, 0.0, 0.125, 0.5]
    assert schedule(stamps, 4_000_000_000, 0.5) == [2.0, 2.0, 3.0, 6.0]
    with pytest.raises(ValueError, match="rate must be > 0"):
        schedule(stamps, 0, 0.0)


# --- unfinished, damaged, missing ------------------------------------------------------


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_unfinished_bag_reads_what_was_flushed(tmp_path, storage):
    items = episode_items(grasps=3, steps=4)
    flushed = 40
    write_bag(
        tmp_path / "bag",
        items[:flushed] + items[flushed : flushed + 7],
        storage,
        finish=False,
        flush_every=flushed,
    )
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    bag = open_bag(tmp_path / "bag")
    assert not bag.finished and "unfinished recording" in bag.note
    assert bag.message_count == flushed
    got = list(read_messages(bag))
    assert [(m.topic, m.timestamp) for m in got] == [(t, ts) for t, ts, _ in items[:flushed]]
    # (CDR padding bytes are not initialised by rclpy, so compare messages, not bytes)
    assert all(same_message(m.message, msg) for m, (_, _, msg) in zip(got, items))


def test_truncated_unfinished_mcap_stops_at_the_last_complete_chunk(tmp_path):
    items = episode_items(grasps=3, steps=4)
    write_bag(tmp_path / "bag", items, finish=False, flush_every=10)
    f = tmp_path / "bag" / "bag.mcap"
    data = f.read_bytes()
    f.write_bytes(data[:-25])  # cut inside the last chunk's message index
    bag = open_bag(tmp_path / "bag")
    assert "ends inside a record" in bag.note
    assert len(items) == 78 and bag.message_count == 70  # 7 flushed chunks; 8 never flushed
    assert [m.timestamp for m in read_raw(bag)] == [ts for _, ts, _ in items[:70]]
    f.write_bytes(data[: -25 - 400])  # now into the last chunk itself
    assert open_bag(tmp_path / "bag").message_count == 60


@pytest.mark.slow
def test_recover_writes_a_finished_bag_that_anyreader_accepts(tmp_path, mns):
    from rosbags.highlevel import AnyReader

    items = episode_items(grasps=2, steps=3)
    write_bag(tmp_path / "bag", items, finish=False, flush_every=5)
    n = 5 * (len(items) // 5)
    out = mns("bag", "recover", str(tmp_path / "bag"))
    assert out.returncode == 0, out.stderr
    assert f"wrote {tmp_path / 'bag_recovered'}: {n} messages" in out.stdout
    with AnyReader([tmp_path / "bag_recovered"]) as reader:
        got = [(c.topic, t) for c, t, _ in reader.messages()]
    assert got == [(t, ts) for t, ts, _ in items[:n]]
    assert not (tmp_path / "bag" / "metadata.yaml").exists()  # the original is untouched
    again = mns("bag", "recover", str(tmp_path / "bag"))
    assert again.returncode == 2 and "exists already" in again.stderr


def _one_line_error(out, *fragments):
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


@pytest.mark.slow
def test_damaged_bags_give_one_clear_error_line(tmp_path, mns):
    good = write_bag(tmp_path / "good", episode_items(grasps=1, steps=2))

    truncated = tmp_path / "truncated"
    shutil.copytree(good, truncated)
    (truncated / "good.mcap").write_bytes((good / "good.mcap").read_bytes()[:-100])
    _one_line_error(mns("bag", "info", str(truncated)), "is damaged", "mns bag recover")
    _one_line_error(mns("play", str(truncated)), "is damaged")

    garbage = tmp_path / "garbage"
    shutil.copytree(good, garbage)
    (garbage / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n: :")
    _one_line_error(mns("bag", "info", str(garbage)), "metadata.yaml is not valid YAML")
    (garbage / "metadata.yaml").write_text("just: text\n")
    _one_line_error(mns("bag", "info", str(garbage)), "no 'rosbag2_bagfile_information'")

    missing_file = tmp_path / "missing_file"
    shutil.copytree(good, missing_file)
    (missing_file / "good.mcap").unlink()
    _one_line_error(mns("bag", "info", str(missing_file)), "good.mcap", "is missing")

    _one_line_error(mns("bag", "info", str(tmp_path / "nowhere")), "does not exist")
    (tmp_path / "empty").mkdir()
    _one_line_error(mns("bag", "info", str(tmp_path / "empty")), "not a rosbag2 bag")
    (tmp_path / "empty" / "x.mcap").write_bytes(b"not mcap at all")
    _one_line_error(mns("bag", "info", str(tmp_path / "empty")), "not a readable MCAP file")


@pytest.mark.slow
def test_truncated_finished_bag_is_salvaged_by_recover(tmp_path, mns):
    items = episode_items(grasps=2, steps=3)
    w = BagWriter(tmp_path / "bag").open()
    for i, (topic, t, msg) in enumerate(items):
        if topic not in w.connections:
            w.add_topic(topic, type_string(type(msg)))
        w.write(topic, t, serialize(msg))
        if i == 19:
            w.flush()  # one complete chunk of 20 messages
            first_chunk_end = (tmp_path / "bag" / "bag.mcap").stat().st_size
    w.close()
    f = tmp_path / "bag" / "bag.mcap"
    f.write_bytes(f.read_bytes()[: first_chunk_end + 100])  # into the second chunk
    out = mns("bag", "recover", str(tmp_path / "bag"), "-o", str(tmp_path / "fixed"))
    assert out.returncode == 0, out.stderr
    bag = open_bag(tmp_path / "fixed")
    assert bag.finished and bag.message_count == 20


@pytest.mark.slow
def test_unknown_message_type_is_a_clear_error(tmp_path, mns):
    w = BagWriter(tmp_path / "bag").open()
    w.add_topic("/odd", "foo_msgs/msg/Bar", msgdef="int32 x\n", digest="RIHS01_" + "ab" * 32)
    w.add_topic("/ok", "std_msgs/msg/String")
    w.write("/odd", 5, b"\x00\x01\x00\x00\x07\x00\x00\x00")
    w.close()
    info = mns("bag", "info", str(tmp_path / "bag"))
    assert info.returncode == 0 and "foo_msgs/msg/Bar | Count: 1" in info.stdout
    _one_line_error(
        mns("play", str(tmp_path / "bag")), "'/odd'", "foo_msgs/msg/Bar", "not installed"
    )
    with pytest.raises(BagError, match="foo_msgs/msg/Bar.*not installed"):
        list(read_messages(tmp_path / "bag"))


def test_other_definition_of_an_installed_type_is_refused(tmp_path):
    w = BagWriter(tmp_path / "bag").open()
    w.add_topic(
        "/e", "mns_msgs/msg/GraspEvent", msgdef="uint8 phase\n", digest="RIHS01_" + "cd" * 32
    )
    w.write("/e", 5, b"\x00\x01\x00\x00\x01")
    w.close()
    with pytest.raises(BagError, match="another definition of mns_msgs/msg/GraspEvent"):
        list(read_messages(tmp_path / "bag"))


# --- grasps and sequences --------------------------------------------------------------


@pytest.mark.slow
def test_bag_info_lists_the_grasps(tmp_path, mns):
    write_bag(tmp_path / "bag", episode_items(grasps=3, steps=4))
    out = mns("bag", "info", str(tmp_path / "bag"), "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["finished"] and doc["message_count"] == 3 * (2 + 4 * 6)
    assert {t["name"]: t["count"] for t in doc["topics"]}["/stsp/input"] == 3 * 4 * 4
    assert [
        (
            g["sequence_id"],
            g["grasp"],
            g["actor"],
            g["perspective"],
            g["steps"],
            g["success"],
            g["complete"],
        )
        for g in doc["grasps"]
    ] == [
        (1, "power", "self", 0, 4, True, True),
        (2, "side", "self", 0, 4, False, True),
        (3, "precision", "self", 0, 4, True, True),
    ]
    text = mns("bag", "info", str(tmp_path / "bag"))
    assert "Grasps:            3 (3 complete)" in text.stdout
    assert "Topic: /stsp/input | Type: mns_msgs/msg/Keypoints | Count: 48" in text.stdout


def test_grasp_events_are_paired_by_sequence_id(tmp_path):
    from mns_msgs.msg import GraspEvent

    def ev(phase, sid, grasp=0):
        return GraspEvent(
            phase=phase, sequence_id=sid, grasp=grasp, steps=3 if phase else 0, success=bool(phase)
        )

    items = [
        ("/mns/grasp_event", 10, ev(1, 9)),  # END of a grasp begun before recording
        ("/mns/grasp_event", 20, ev(0, 1, 2)),
        ("/mns/grasp_event", 30, ev(0, 2, 1)),
        ("/mns/grasp_event", 40, ev(1, 1, 2)),
        ("/mns/grasp_event", 50, ev(0, 3)),
    ]
    write_bag(tmp_path / "bag", items)
    found = grasps(tmp_path / "bag")
    assert [(g.sequence_id, g.grasp, g.complete, g.start_ns, g.end_ns) for g in found] == [
        (9, "power", False, None, 10),
        (1, "precision", True, 20, 40),
        (2, "side", False, 30, None),
        (3, "power", False, 50, None),
    ]


def test_sequences_take_id_tagged_messages_by_id_and_others_by_time(tmp_path):
    from mns_msgs.msg import GraspEvent, SparseCode
    from sensor_msgs.msg import JointState

    def ev(phase, sid):
        return GraspEvent(phase=phase, sequence_id=sid, steps=2 if phase else 0)

    js = lambda x: JointState(name=["a"], position=[float(x)])
    items = [
        ("/joint_states", 5, js(0)),
        ("/f5/code", 8, SparseCode(sequence_id=1, step=0)),  # received before START
        ("/mns/grasp_event", 10, ev(0, 1)),
        ("/joint_states", 15, js(1)),
        ("/f5/code", 16, SparseCode(sequence_id=1, step=1)),
        ("/mns/grasp_event", 20, ev(1, 1)),
        ("/joint_states", 25, js(2)),
        ("/f5/code", 26, SparseCode(sequence_id=1, step=1, final=True)),  # after END
        ("/f5/code", 27, SparseCode(sequence_id=0)),  # outside grasps
        ("/f5/code", 28, SparseCode(sequence_id=99)),
    ]  # a grasp not in the bag
    write_bag(tmp_path / "bag", items)
    [seq] = grasp_sequences(tmp_path / "bag", ["/joint_states", "/f5/code"])
    assert [m.message.position[0] for m in seq.messages["/joint_states"]] == [1.0]
    assert [(m.message.step, m.message.final) for m in seq.messages["/f5/code"]] == [
        (0, False),
        (1, False),
        (1, True),
    ]


@pytest.mark.slow
def test_no_grasp_events_where_grasps_are_required(tmp_path, mns):
    from sensor_msgs.msg import JointState

    write_bag(tmp_path / "bag", [("/joint_states", 5, JointState(name=["a"], position=[0.0]))])
    with pytest.raises(BagError, match="has no grasp events"):
        grasp_sequences(tmp_path / "bag", ["/joint_states"])
    _one_line_error(mns("bag", "grasps", str(tmp_path / "bag")), "has no grasp events")
    info = mns("bag", "info", str(tmp_path / "bag"))  # info merely reports none
    assert info.returncode == 0 and "Grasps:            0 (0 complete)" in info.stdout


# --- bag -> GraspDataset -----------------------------------------------------------------


def test_dataset_from_a_bag_of_own_grasps(tmp_path):
    write_bag(tmp_path / "bag", episode_items(grasps=4, steps=5))
    ds = dataset_from_bags([tmp_path / "bag"], episodes.JOINTS, JOINT_RANGE, RETINA_RANGE)
    check_episode_dataset(ds, 4, 5)
    ds.save(str(tmp_path / "ds.npz"))
    back = GraspDataset.load(str(tmp_path / "ds.npz"))
    assert back.meta["source"] == "bags" and len(back) == 4


def test_dataset_names_the_grasp_with_missing_views(tmp_path):
    items = [
        it
        for it in episode_items(grasps=2, steps=3)
        if not (
            it[0] == "/stsp/input"
            and it[2].sequence_id == 2
            and it[2].perspective == 180
            and it[2].step == 1
        )
    ]
    write_bag(tmp_path / "bag", items)
    with pytest.raises(
        ValueError, match=r"grasp 2 \(side\): /stsp/input lacks step\(s\) 1 of 3 at perspective 180"
    ):
        dataset_from_bags([tmp_path / "bag"], episodes.JOINTS, JOINT_RANGE, RETINA_RANGE)
    with pytest.raises(ValueError, match="lacks joint"):
        dataset_from_bags(
            [tmp_path / "bag"], ["elbow"] + list(episodes.JOINTS[1:]), JOINT_RANGE, RETINA_RANGE
        )


def test_sequence_gaps_count_what_each_publisher_sent_and_never_came():
    from mns_ros.ros.gaps import SequenceGaps

    gaps = SequenceGaps()
    a, b = {"data": b"\x01" * 16}, {"data": b"\x02" * 16}
    for seq in (1, 2, 3, 7, 8):  # 4, 5, 6 of publisher a lost
        gaps.see("/joint_states", a, seq)
    for seq in (1, 2, 3):  # another publisher counts on its own
        gaps.see("/joint_states", b, seq)
    for seq in (5, 6, 9):  # first seen at 5: joined late, no loss; 7, 8 lost
        gaps.see("/f5/code", a, seq)
    gaps.see("/f5/code", a, 4)  # out of order: no loss, no going back
    gaps.see("/clock", None, 5)  # a middleware without numbers: nothing counted
    gaps.see("/clock", a, None)
    assert gaps.lost == {"/joint_states": 3, "/f5/code": 2}


def test_a_player_waits_for_the_nodes_that_read_each_played_topic_under_any_namespace():
    from mns_ros.bags.player import subscribers_of

    played = ["/mns/grasp_event", "/robot1/arm/keypoints", "/joint_states", "/clock"]
    assert subscribers_of(played, ["camera", "stsp", "f5"]) == {
        "/mns/grasp_event": {"camera", "stsp", "f5"},
        "/robot1/arm/keypoints": {"camera"},
        "/joint_states": {"f5"},
        "/clock": {"camera", "stsp", "f5"},
    }


def test_bag_info_prints_the_layout_of_ros2_bag_info(tmp_path):
    from mns_ros.cli.bag import ros2_bag_info

    write_bag(tmp_path / "bag", episode_items(grasps=1, steps=2))
    bag = open_bag(tmp_path / "bag")
    lines = ros2_bag_info(bag).split("\n")
    labels = ["Files", "Bag size", "Storage id", "ROS Distro", "Duration", "Start", "End"]
    labels += ["Messages", "Topic information"]
    assert lines[0] == ""  # ros2 bag info starts with an empty line
    assert [line[:19] for line in lines[1:10]] == [f"{n + ':':<19}" for n in labels]
    assert lines[1][19:] == bag.files[0].name
    assert lines[4] == f"ROS Distro:        {bag.ros_distro or 'unknown'}"
    ns = bag.duration_ns
    assert lines[5] == f"Duration:          {ns // 10**9}.{ns % 10**9:09d}s"
    assert lines[6].endswith(
        f".{bag.start_ns % 10**9:09d} ({bag.start_ns // 10**9}.{bag.start_ns % 10**9:09d})"
    )
    topics = [line[19:] for line in lines[9:] if line[19:].startswith("Topic: ")]
    assert [t.split(" | ")[0] for t in topics] == sorted(f"Topic: {n}" for n in bag.topics)
    assert all(t.endswith(" | Serialization Format: cdr") for t in topics)
    assert all(line.startswith(" " * 19) for line in lines[10 : 9 + len(topics)])
    assert lines[-2:] == ["Service:           0", "Service information: "]
