"""Bags of observed grasps, end to end over DDS (issue 7), on the session's
`mns demo --record` bag (conftest.demo_recording: the robot's own grasps, two per type, and
the demonstrator's held-out grasps from four perspectives):

- the bag holds what the demo saw (independent reader, the demo's own report);
- its visual input (the keypoints, into the camera; or the retina, /stsp/input, into STSp)
  with the joint states and grasp events, played by `mns play` into a fresh graph without
  the simulator and the motor node (the same run), gives the same final /f5/mirror codes
  and /mns/recognition as were recorded - and the same codes of every map, live steps
  included, with the same simulation-time stamps;
- `mns train --from-bag` makes a run of the robot's own grasps in it (exactly the
  sequences F5 and STSp saw), and the graph runs on that run;
- an interrupted demo finishes its bag (sqlite3, read back by rosbags); a killed one
  leaves what it flushed readable;
- bad bags are one error line and exit status 2 for every verb that reads them.
Graphs run one at a time (each test starts and stops its own)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import MNS, alive, client_of, diagnostics_until, fast_params, graph_up

from mns_ros.body import GRASPS
from mns_ros.client import CODE_TOPICS, Sequence
from mns_ros.client.demo import RECORD_TOPICS
from mns_ros.graph import TOPICS
from mns_ros.pipeline.plumbing import TINY
from mns_ros.ros.stamps import stamp_ns as ns

pytestmark = pytest.mark.graph
RECORDED = {t if t.startswith("/") else "/" + t for t in RECORD_TOPICS}
LEARNING_ONLY = {"/" + n for n, t in TOPICS.items() if t.learning}  # silent in a demo

# The two ways to replay the visual input (docs/BAGS.md): the keypoints, which the camera
# projects again, or the retina (/stsp/input) straight into STSp; with the joint states
# (into F5) and the grasp events. Nodes started, topics played, playback rate.
REPLAYS = {
    "keypoints": (
        ("camera", "f5", "stsp", "bal_pf", "stsa"),
        ("/arm/keypoints", "/joint_states", "/mns/grasp_event"),
        "2",
    ),
    "retina": (
        ("f5", "stsp", "bal_pf", "stsa"),
        ("/stsp/input", "/joint_states", "/mns/grasp_event"),
        "4",
    ),
}
OUTPUTS = ("/stsp/input",) + tuple("/" + t for t in CODE_TOPICS) + ("/mns/recognition",)
SELF, OTHER = 0, 1


def recorded_sequences(bag) -> dict[int, Sequence]:
    """What the bag holds about each grasp, in the client's form."""
    from mns_ros.bags.grasps import grasp_sequences

    out = {}
    for gs in grasp_sequences(bag, OUTPUTS):
        s = Sequence(gs.grasp.sequence_id, start=gs.grasp.start_event, end=gs.grasp.end_event)
        s.inputs = [m.message for m in gs.messages["/stsp/input"]]
        for topic, key in CODE_TOPICS.items():
            s.codes[key] = [m.message for m in gs.messages["/" + topic]]
        s.recognitions = [m.message for m in gs.messages["/mns/recognition"]]
        out[s.seq] = s
    return out


def _code(c) -> tuple:
    return (
        tuple(c.active),
        int(c.step),
        ns(c.header.stamp),
        np.asarray(c.activations, np.float32).tobytes(),
    )


def _recognition(r) -> tuple:
    return (
        int(r.grasp),
        np.asarray(r.scores, np.float32).tobytes(),
        int(r.perspective),
        ns(r.header.stamp),
    )


def differences(rec: Sequence, rep: Sequence) -> list[str]:
    """Everything in which a replayed sequence differs from the recorded one: the retina
    input, each map's final code (units, step, stamp, activations) and live codes of steps
    0..T-1 (a step after END shown live and retracted may differ), the recognitions."""
    T = int(rec.end.steps)
    out = []

    def inputs(s):
        return {
            (int(m.perspective), int(m.step)): (
                ns(m.header.stamp),
                np.asarray(m.retina, np.float32).tobytes(),
            )
            for m in s.inputs
            if m.step < T
        }

    if inputs(rec) != inputs(rep):
        out.append(
            f"/stsp/input: {len(inputs(rec))} recorded, {len(inputs(rep))} replayed, differing"
        )
    for key in rec.codes:
        a, b = rec.final(key), rep.final(key)
        if (a is None) != (b is None) or (a is not None and _code(a) != _code(b)):
            out.append(
                f"final {key} code: recorded {a and list(a.active)}, replayed "
                f"{b and list(b.active)}"
            )
        live = lambda s, key=key: {
            int(c.step): _code(c) for c in s.codes[key] if not c.final and c.step < T
        }
        if live(rec) != live(rep):
            a, b = live(rec), live(rep)
            steps = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            out.append(
                f"live {key} codes differ at steps {steps[:5]} (of {T}): recorded "
                f"{[a.get(k, (None,))[:3] for k in steps[:2]]}, replayed "
                f"{[b.get(k, (None,))[:3] for k in steps[:2]]}"
            )
    for source in ("mirror", "stsa"):
        a, b = rec.final_recognition(source), rep.final_recognition(source)
        if (a is None) != (b is None) or (a is not None and _recognition(a) != _recognition(b)):
            out.append(
                f"final recognition from {source}: recorded {a and a.grasp}, replayed "
                f"{b and b.grasp}"
            )
        live = lambda s, source=source: {
            int(r.step): _recognition(r)
            for r in s.recognitions
            if r.source == source and not r.final and r.step < T
        }
        if live(rec) != live(rep):
            out.append(f"live recognitions from {source} differ")
    return out


# ----------------------------------------------------------------------------- the bag
def test_the_demo_bag_holds_what_the_demo_saw(demo_recording, mns):
    from rosbags.highlevel import AnyReader

    assert demo_recording.proc.returncode == 0, (
        demo_recording.proc.stdout[-3000:] + demo_recording.proc.stderr
    )
    rows, bag = demo_recording.result["grasps"], demo_recording.bag
    assert demo_recording.result["bag"]["lost"] == {}  # nothing the graph sent went missing
    info = mns("bag", "info", str(bag), "--json")
    assert info.returncode == 0, info.stderr
    doc = json.loads(info.stdout)
    assert doc["finished"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 8 and meta["storage_identifier"] == "mcap"  # the default storage
    assert (
        meta["relative_file_paths"] == [f"{bag.name}.mcap"]
        and meta["message_count"] == doc["message_count"]
    )
    counts = {t["name"]: t["count"] for t in doc["topics"]}
    assert set(counts) == RECORDED, counts
    assert all(c for t, c in counts.items() if t not in LEARNING_ONLY), counts
    assert [
        (g["sequence_id"], g["grasp"], g["actor"], g["perspective"], g["steps"], g["complete"])
        for g in doc["grasps"]
    ] == [
        (
            r["seq"],
            GRASPS[r["grasp"]],
            ("self", "other")[r["actor"]],
            r["perspective"],
            r["steps"],
            True,
        )
        for r in rows
    ]
    # every visual step the demo saw, once: four perspectives of each own grasp, one of each
    # observed grasp (a step after END that the gates retract may be there too: docs/GRAPH.md)
    from mns_ros.bags.reader import read_messages

    steps = {r["seq"]: r["steps"] for r in rows}
    seen = [
        (m.message.sequence_id, m.message.perspective, m.message.step)
        for m in read_messages(bag, ["/stsp/input"])
    ]
    inside = [k for k in seen if k[2] < steps[k[0]]]
    assert (
        len(inside)
        == len(set(inside))
        == sum(r["steps"] * (4 if r["actor"] == SELF else 1) for r in rows)
    )
    assert all(k[2] == steps[k[0]] for k in seen if k not in set(inside)), sorted(
        set(seen) - set(inside)
    )

    with AnyReader([bag]) as reader:  # an independent reader
        assert {c.topic: c.msgcount for c in reader.connections} == counts
        types = {c.topic: c.msgtype for c in reader.connections}
        finals = {}
        for c, _, raw in reader.messages(
            [c for c in reader.connections if c.topic == "/f5/mirror"]
        ):
            m = reader.deserialize(raw, c.msgtype)
            if m.final:
                finals[int(m.sequence_id)] = m.active.tolist()
    assert (
        types["/f5/mirror"] == "mns_msgs/msg/SparseCode"
        and types["/clock"] == "rosgraph_msgs/msg/Clock"
    )
    assert finals == {r["seq"]: r["mirror"] for r in rows}  # the codes the demo reported
    recorded = recorded_sequences(bag)
    assert all(
        recorded[r["seq"]].final_recognition("mirror").grasp == r["recognised_mirror"] for r in rows
    )


# -------------------------------------------------------------------------- the replay
@pytest.mark.parametrize("visual", sorted(REPLAYS))
def test_replaying_the_visual_input_reproduces_the_mirror_codes_and_recognitions(
    visual, demo_recording, graph_run, ros_node, processes, tmp_path
):
    nodes, played, rate = REPLAYS[visual]
    bag = demo_recording.bag
    recorded = recorded_sequences(bag)
    observed = [s for s in recorded.values() if s.actor == OTHER]
    assert len(observed) == 12 and len(recorded) == 18
    with graph_up(tmp_path, graph_run.path, only=nodes) as up:
        client = client_of(ros_node, graph_run)
        outputs = [t for t in OUTPUTS if t not in played]  # of the graph, before playing
        assert client.poll(lambda: not client.unmatched(outputs), 30), client.unmatched(outputs)
        # Playback waits for a subscriber on every played topic; /clock has none in the
        # graph, so it starts when this test subscribes to /clock: once the graph's nodes
        # and the player have matched each other both ways (their /diagnostics say so).
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        clock = []  # subscribed before playing: the nodes' own /clock readers may start it
        ros_node.create_subscription(
            Clock,
            "/clock",
            lambda m: clock.append(ns(m.clock)),
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE),
        )
        log = open(tmp_path / "play.log", "w")
        player = processes(
            MNS,
            "play",
            str(bag),
            "--topics",
            *played,
            "/clock",
            "--rate",
            rate,
            "--wait-for-nodes",
            *nodes,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        # A starved node's /diagnostics can lag a short play: once the player has ended
        # cleanly its matching can no longer be seen, and what it delivered is checked below.
        missing = client.wait_matched([*nodes, "mns_player"], 60)
        assert not missing or player.poll() == 0, (missing, (tmp_path / "play.log").read_text())
        assert client.poll(lambda: player.poll() is not None, 120), (
            tmp_path / "play.log"
        ).read_text()
        assert player.returncode == 0, (tmp_path / "play.log").read_text()
        for seq in recorded:
            r = client.result(seq, 30, ("stsp", "mirror", "stsa"), ("mirror", "stsa"))
            assert r.ok, f"sequence {seq} was not replayed in full: {r.reason}\n{up.node_logs()}"
        assert not any("exited" in line for line in up.lines), up.lines

    for seq, rec in recorded.items():
        rep = client.sequences[seq]
        assert differences(rec, rep) == [], (
            f"sequence {seq} ({GRASPS[rec.start.grasp]}, actor {rec.actor})"
        )
    # what the issue asks, spelled out: observed grasps' final mirror codes and recognitions ...
    for rec in observed:
        rep = client.sequences[rec.seq]
        assert list(rep.final("mirror").active) == list(rec.final("mirror").active)
        for source in ("mirror", "stsa"):
            a, b = rec.final_recognition(source), rep.final_recognition(source)
            assert (b.grasp, list(b.scores), b.perspective) == (
                a.grasp,
                list(a.scores),
                a.perspective,
            )
        # ... stamped with the simulation time of the grasp's last step, as recorded
        assert (
            ns(rep.final("mirror").header.stamp)
            == ns(rec.end.header.stamp)
            == ns(rec.final("mirror").header.stamp)
        )
    # simulation time (seconds since the simulator started), not the replay's wall clock
    end = max(ns(s.end.header.stamp) for s in recorded.values())
    assert 0 < end < 3600 * 10**9 and clock and max(clock) < end + 10 * 10**9
    assert client.sequences.keys() >= recorded.keys()


# ------------------------------------------------------------------------ training from it
@pytest.fixture(scope="module")
def bag_run(demo_recording, graph_run, tmp_path_factory):
    """`mns train --from-bag` on the demo's bag (the robot's own grasps in it)."""
    out = tmp_path_factory.mktemp("bag_run") / "run"
    sets = [a for s in TINY for a in ("--set", s)]
    proc = subprocess.run(
        [
            MNS,
            "train",
            "--from-bag",
            str(demo_recording.bag),
            "--encoding",
            str(graph_run.path),
            "--out",
            str(out),
            "--quiet",
            "--no-report",
            "--seed",
            "3",
            *sets,
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return proc, out


def test_train_from_the_bag_of_the_robots_own_grasps(bag_run, demo_recording, graph_run):
    from mns_ros.pipeline.rundir import RunDir

    proc, out = bag_run
    assert proc.returncode == 0, proc.stdout + proc.stderr
    run = RunDir(out).validate()
    source = run.manifest()["dataset"]
    assert source["kind"] == "bags" and source["path"] == [os.path.abspath(demo_recording.bag)]
    ds = run.dataset()
    own = {r["seq"]: r for r in demo_recording.result["grasps"] if r["actor"] == SELF}
    assert [row["sequence_id"] for row in ds.meta["rows"]] == list(own)  # every own grasp, in order
    assert [int(g) for g in ds.grasp] == [own[s]["grasp"] for s in own]
    assert [int(i) for i in ds.instance] == [0, 0, 0, 1, 1, 1]
    assert ds.meta["camera"] == graph_run.dataset().meta["camera"]  # the eye that made the retina
    assert run.encoding().to_json() == graph_run.encoding().to_json()
    # the arm moves as in the bag: the recording run's executive policy is the run's
    assert (out / "executive.npz").read_bytes() == graph_run.file("executive.npz").read_bytes()
    # the rows are exactly the sequences the live maps encoded: the recording run's F5 on
    # the motor rows gives the F5 code recorded live, its STSp + BAL on the 0 deg visual
    # rows the recorded mirror code
    mind = graph_run.mind()
    recorded = recorded_sequences(demo_recording.bag)
    for i, seq in enumerate(own):
        assert ds.motor[i].shape == (own[seq]["steps"], 16) and ds.visual[i].shape == (
            4,
            own[seq]["steps"],
            40,
        )
        assert mind.f5.encode(ds.motor[i]).tolist() == list(recorded[seq].final("f5").active)
        assert mind.observe(ds.visual[i][0]).mirror.tolist() == list(
            recorded[seq].final("mirror").active
        )
        for k, p in enumerate((0, 90, 180, 270)):
            assert np.array_equal(ds.visual[i][k], recorded[seq].visual(p).astype(np.float32))


def test_a_bag_trained_run_drives_the_graph(bag_run, ros_node, tmp_path):
    from mns_ros.pipeline.rundir import RunDir

    proc, out = bag_run
    assert proc.returncode == 0, proc.stderr
    run = RunDir(out)
    mind = run.mind()
    with graph_up(tmp_path, out, params=fast_params(tmp_path)) as up:
        client = client_of(ros_node, run)
        client.wait_ready(30)
        r = client.grasp("side", "demonstrator", 180, timeout=90, need=("mirror", "stsa"))
        assert r.ok, f"{r.reason}{up.node_logs()}"
        s = r.sequence
        offline = mind.observe(s.visual())
        assert list(s.final("mirror").active) == offline.mirror.tolist()
        assert s.final_recognition("mirror").grasp == offline.grasp_mirror
        assert s.final_recognition("stsa").grasp == offline.grasp_stsa
        r = client.grasp("precision", timeout=90, need=("f5", "mirror"), recognitions=())
        assert r.ok, f"{r.reason}{up.node_logs()}"  # and one of its own
        s = r.sequence
        assert (
            list(s.final("f5").active)
            == mind.f5.encode(mind.encoding.motor(client.motor_sequence(s))).tolist()
        )
    for node in ("f5", "stsp", "stsa"):  # each loaded the bag-trained run
        assert f"from {out}" in (up.log_dir / f"{node}.log").read_text()
    assert (
        f"executive policy {out / 'executive.npz'}" in (up.log_dir / "cacla_motor.log").read_text()
    )


# ------------------------------------------------------------- an interrupted or killed demo
@contextmanager
def demo_recording_to(tmp_path, run, bag, ros_node, *options: str):
    """`mns demo --record bag` in the background, with the PIDs of its seven nodes (from
    their /diagnostics): a demo killed with SIGKILL leaves them running, so they are
    stopped here by PID whatever happens."""
    log = open(tmp_path / "demo.log", "w")
    demo = subprocess.Popen(
        [
            MNS,
            "demo",
            "--run",
            str(run),
            "--instances",
            "1",
            "--rate",
            "4",
            "--record",
            str(bag),
            *options,
            "--log-dir",
            str(tmp_path / "logs"),
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
    )
    demo.pids = {}
    try:
        seen = diagnostics_until(
            ros_node, {}, 90, until=lambda d: len(d) >= 7 or demo.poll() is not None
        )
        demo.pids = {name: int(values["pid"]) for name, values in seen.items() if "pid" in values}
        assert len(demo.pids) == 7, (sorted(seen), (tmp_path / "demo.log").read_text())
        yield demo
    finally:
        if demo.poll() is None:
            demo.kill()
            demo.wait(10)
        for pid in demo.pids.values():
            if alive(pid):
                os.kill(pid, signal.SIGINT)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and any(alive(p) for p in demo.pids.values()):
            time.sleep(0.1)
        for pid in demo.pids.values():
            if alive(pid):
                os.kill(pid, signal.SIGKILL)


def _wait_for_grasps(bag: Path, n: int, proc, timeout: float = 120.0) -> bool:
    """Until the bag on disk (flushed every second) holds ``n`` complete grasps."""
    from mns_ros.bags.grasps import grasps
    from mns_ros.bags.reader import BagError, open_bag

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if sum(g.complete for g in grasps(open_bag(bag))) >= n:
                return True
        except BagError:  # not created yet, or nothing flushed yet
            pass
        time.sleep(0.2)
    return False


def test_an_interrupted_demo_finishes_its_bag(graph_run, tmp_path, ros_node):
    """Ctrl-C mid-demo, recording to sqlite3 (the storage on request)."""
    from rosbags.highlevel import AnyReader

    from mns_ros.bags.grasps import grasps
    from mns_ros.bags.reader import open_bag

    bag = tmp_path / "bag"
    with demo_recording_to(tmp_path, graph_run.path, bag, ros_node, "--storage", "sqlite3") as demo:
        assert _wait_for_grasps(bag, 1, demo), (tmp_path / "demo.log").read_text()
        demo.send_signal(signal.SIGINT)  # Ctrl-C
        assert demo.wait(60) == 130, (tmp_path / "demo.log").read_text()
        assert not [n for n, p in demo.pids.items() if alive(p)]  # the demo stopped its nodes
    text = (tmp_path / "demo.log").read_text()
    assert "mns demo: interrupted" in text and f"to {bag} (finished" in text
    opened = open_bag(bag)
    assert opened.finished and (bag / "metadata.yaml").is_file()
    assert sum(g.complete for g in grasps(opened)) >= 1
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 8 and meta["storage_identifier"] == "sqlite3"
    assert meta["relative_file_paths"] == ["bag.db3"]
    with AnyReader([bag]) as reader:  # an independent reader
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        events = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages(
                [c for c in reader.connections if c.topic == "/mns/grasp_event"]
            )
        ]
    assert set(counts) == RECORDED and counts == {t: i.count for t, i in opened.topics.items()}
    assert (
        types["/mns/grasp_event"] == "mns_msgs/msg/GraspEvent"
        and types["/joint_states"] == "sensor_msgs/msg/JointState"
    )
    # START and END of one grasp at least: its RESULT comes after the hold, which the Ctrl-C
    # may cut short
    assert len(events) == counts["/mns/grasp_event"] >= 2


def test_a_killed_demo_leaves_a_readable_bag(graph_run, tmp_path, ros_node, mns):
    from mns_ros.bags.grasps import grasps
    from mns_ros.bags.reader import open_bag

    bag = tmp_path / "bag"
    with demo_recording_to(tmp_path, graph_run.path, bag, ros_node) as demo:
        assert _wait_for_grasps(bag, 1, demo), (tmp_path / "demo.log").read_text()
        demo.send_signal(signal.SIGKILL)
        demo.wait(10)
    assert not (bag / "metadata.yaml").exists()
    opened = open_bag(bag)
    assert not opened.finished and "unfinished recording" in opened.note
    assert sum(g.complete for g in grasps(opened)) >= 1
    info = mns("bag", "info", str(bag))
    assert info.returncode == 0 and "unfinished recording" in info.stdout, info.stderr
    fixed = mns("bag", "recover", str(bag), "-o", str(tmp_path / "fixed"))
    assert fixed.returncode == 0, fixed.stderr
    assert open_bag(tmp_path / "fixed").finished


# ---------------------------------------------------------------------------- bad bags
def _bad_bags(tmp: Path, demo_bag: Path) -> dict[str, Path]:
    """Small bags, each wrong in one way, cut from the demo's bag."""
    from mns_ros.bags.reader import open_bag
    from mns_ros.bags.writer import BagWriter

    src = open_bag(demo_bag)
    # up to the end of the first observed grasp: the robot's own grasps and that one
    t_end = min(
        ns(g.end.header.stamp) for g in recorded_sequences(demo_bag).values() if g.actor == OTHER
    )

    def copy(
        name: str, keep=lambda topic, msg: True, retype: dict | None = None, finish: bool = True
    ) -> Path:
        from rclpy.serialization import deserialize_message

        from mns_ros.bags.reader import message_classes

        classes = message_classes(src, ["/mns/grasp_event", "/joint_states", "/stsp/input"])
        w = BagWriter(tmp / name).open()
        for topic in ("/mns/grasp_event", "/joint_states", "/stsp/input"):
            info = src.topics[topic]
            if (retype or {}).get(topic):
                w.add_topic(topic, retype[topic], msgdef="int32 x\n", digest="RIHS01_" + "ab" * 32)
            else:
                w.add_topic(
                    topic, info.type, info.offered_qos, msgdef=info.msgdef, digest=info.digest
                )
        for m in src.raw(["/mns/grasp_event", "/joint_states", "/stsp/input"]):
            msg = deserialize_message(m.data, classes[m.topic])
            if ns(msg.header.stamp) <= t_end and keep(m.topic, msg):
                w.write(m.topic, m.timestamp, m.data)
        if finish:
            w.close()
        else:  # as a killed recorder leaves it: flushed chunks, no summary, no metadata
            w.flush()
            w._writer.storage.bio.close()
        return tmp / name

    good = copy("good")
    bags = {}
    truncated = tmp / "truncated"
    shutil.copytree(good, truncated)
    f = truncated / "good.mcap"
    f.write_bytes(f.read_bytes()[: f.stat().st_size * 2 // 3])
    bags["truncated"] = truncated
    garbage = tmp / "garbage"
    shutil.copytree(good, garbage)
    (garbage / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n: :")
    bags["garbage"] = garbage
    bags["unknown_type"] = copy("unknown_type", retype={"/joint_states": "foo_msgs/msg/JointState"})
    bags["no_events"] = copy("no_events", keep=lambda topic, msg: topic != "/mns/grasp_event")
    bags["unfinished"] = copy("unfinished", finish=False)
    bags["others_only"] = copy(
        "others_only", keep=lambda topic, msg: topic != "/mns/grasp_event" or msg.actor == OTHER
    )
    return bags


# verb -> bag -> the error's fragment (None: the verb accepts that bag)
OK = None
EXPECTED = {  # verb -> bag -> the fragment of its one error line (OK: the verb accepts the bag)
    "info": {
        "truncated": "is damaged",
        "garbage": "not valid YAML",
        "unknown_type": OK,
        "no_events": OK,
        "others_only": OK,
        "unfinished": OK,
    },
    "grasps": {
        "truncated": "is damaged",
        "garbage": "not valid YAML",
        "unknown_type": "not installed",
        "no_events": "has no grasp events",
        "others_only": OK,
        "unfinished": OK,
    },
    "play": {
        "truncated": "is damaged",
        "garbage": "not valid YAML",
        "unknown_type": "not installed",
        "no_events": OK,
        "unfinished": OK,
    },
    "train": {
        "truncated": "is damaged",
        "garbage": "not valid YAML",
        "unknown_type": "not installed",
        "no_events": "has no grasp events",
        "others_only": "no complete grasps by actor 'self'",
        "unfinished": OK,
    },
    "recover": {
        "truncated": "nothing to recover",  # one chunk, cut: no complete message in it
        "garbage": OK,
        "unknown_type": OK,
        "no_events": OK,
        "unfinished": OK,
    },
}


def run_mns(argv: list[str]) -> tuple[int, str, str]:
    """`mns ARGV` in this process, as its console script runs it (mns_ros.cli.main: every
    error it does not report as one line would escape here as an exception): (exit
    status, stdout, stderr). The bad-bag matrix runs 29 commands; a process each would
    spend most of its time importing."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    from mns_ros.cli import main

    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code
    return int(code or 0), out.getvalue(), err.getvalue()


def test_bad_bags_are_one_error_line_for_every_verb(demo_recording, graph_run, tmp_path):
    bags = _bad_bags(tmp_path, demo_recording.bag)
    sets = [a for s in TINY for a in ("--set", s)]
    argv = {
        "info": lambda bag, i: ["bag", "info", str(bag)],
        "grasps": lambda bag, i: ["bag", "grasps", str(bag)],
        "play": lambda bag, i: ["play", str(bag), "--rate", "1000"],
        "recover": lambda bag, i: [
            "bag",
            "recover",
            str(bag),
            "-o",
            str(tmp_path / f"recovered{i}"),
        ],
        "train": lambda bag, i: [
            "train",
            "--from-bag",
            str(bag),
            "--encoding",
            str(graph_run.path),
            "--quiet",
            "--no-report",
            "--out",
            str(tmp_path / f"run{i}"),
            *sets,
        ],
    }
    wrong = []
    for i, (verb, name, fragment) in enumerate(
        (v, n, f) for v, per_bag in EXPECTED.items() for n, f in per_bag.items()
    ):
        code, _, err = run_mns(argv[verb](bags[name], i))
        lines = err.strip().splitlines()
        if fragment is OK:
            ok = code == 0
        else:
            ok = (
                code == 2
                and len(lines) == 1
                and fragment in lines[0]
                and str(bags[name]) in lines[0]
            )
        if not ok:
            wrong.append(f"{verb} {name}: exit {code}, stderr {err.strip()[-400:]!r}")
    assert wrong == []


def test_demo_record_refuses_an_existing_path_and_a_missing_folder(graph_run, tmp_path, mns):
    (tmp_path / "taken").mkdir()
    for argv, fragment in (
        (["--record", str(tmp_path / "taken")], "exists already"),
        (["--record", str(tmp_path / "no" / "bag")], "no directory"),
        (["--storage", "sqlite3"], "--storage needs --record"),
    ):
        out = mns("demo", "--run", str(graph_run.path), *argv)
        lines = out.stderr.strip().splitlines()
        assert out.returncode == 2 and len(lines) == 1 and fragment in lines[0], out.stderr
