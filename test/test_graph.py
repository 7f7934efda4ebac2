"""The live graph as separate processes, started the way a user starts it (`mns up`):
an observed grasp's final mirror code equals the offline pipeline's; the robot's own
grasp is encoded by F5 exactly as offline; malformed messages on every input topic are
dropped and counted while every node keeps running; bal_pf killed mid-grasp is started
again and the graph carries on. One graph serves the module (started once, by the
fixture); `mns up` stopping every node on SIGTERM has a graph of its own, in a namespace."""

from __future__ import annotations

import copy
import os
import signal

import numpy as np
import pytest
from helpers import alive, client_of, diagnostics_until, fast_params, graph_up

from mns_ros.body import N_ARM
from mns_ros.client import GraspStatus
from mns_ros.graph import GRAPH
from mns_ros.motor.episode import start_posture
from mns_ros.ros.stamps import stamp_ns

pytestmark = pytest.mark.graph

SELF, OTHER = 0, 1
POWER, SIDE, PRECISION = 0, 1, 2
GRASP_TIMEOUT = 90.0


@pytest.fixture(scope="module")
def graph(graph_run, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("graph")
    with graph_up(tmp, graph_run.path, params=fast_params(tmp), respawn=True) as up:
        yield up


@pytest.fixture
def client(ros_node, graph_run, graph):
    c = client_of(ros_node, graph_run)
    c.wait_ready(30)  # both ways, so no START goes unheard
    return c


def grasp(client, graph, grasp, actor, perspective, need, recognitions=()):
    r = client.grasp(
        grasp, actor, perspective, timeout=GRASP_TIMEOUT, need=need, recognitions=recognitions
    )
    assert r.ok, f"sequence {r.seq}: {r.status.value}: {r.reason}\n{graph.node_logs()}"
    return r.sequence


# --------------------------------------------------------------------------- the tests
def test_observed_grasp_final_mirror_equals_the_offline_pipeline(graph, client, graph_run):
    mind = graph_run.mind()
    s = grasp(
        client,
        graph,
        SIDE,
        OTHER,
        90,
        need=("stsp", "mirror", "stsa"),
        recognitions=("mirror", "stsa"),
    )
    T = int(s.end.steps)
    visual = s.visual()
    assert T >= 5 and visual.shape == (T, 40)
    assert all(int(m.actor) == OTHER and int(m.perspective) == 90 for m in s.inputs)

    # the offline pipeline on the very visual sequence the camera sent
    offline = mind.observe(visual)
    assert list(s.final("mirror").active) == offline.mirror.tolist()
    assert list(s.final("stsp").active) == offline.stsp.tolist()
    assert list(s.final("stsa").active) == offline.stsa.tolist()
    assert s.final_recognition("mirror").grasp == offline.grasp_mirror
    assert np.allclose(s.final_recognition("mirror").scores, offline.scores_mirror, atol=1e-6)
    assert s.final_recognition("stsa").grasp == offline.grasp_stsa
    assert s.final_recognition("mirror").perspective == 90

    # live steps: the STSp code after each step, and BAL's mirror code of it
    mind.stsp.reset()
    live_stsp = {c.step: c for c in s.codes["stsp"] if not c.final}
    live_mirror = {c.step: c for c in s.codes["mirror"] if not c.final}
    # (a step after END that arrived before the END is shown live and then retracted)
    assert set(range(T)) <= set(live_stsp) and set(range(T)) <= set(live_mirror)
    for step, r in enumerate(visual):
        assert list(live_stsp[step].active) == mind.stsp.step(r).tolist()
        assert (
            list(live_mirror[step].active)
            == mind.mirror(np.asarray(live_stsp[step].active))[1].tolist()
        )
    # stamped with simulation time: the input's, and the final with the END's (last step)
    input_stamps = sorted({stamp_ns(m.header.stamp) for m in s.inputs if m.step < T})
    assert [stamp_ns(live_mirror[k].header.stamp) for k in range(T)] == input_stamps
    assert (
        stamp_ns(s.final("mirror").header.stamp) == stamp_ns(s.end.header.stamp) == input_stamps[-1]
    )
    assert stamp_ns(s.start.header.stamp) == input_stamps[0]
    # F5 encodes only the robot's own grasps
    assert s.codes["f5"] == []


def test_a_grasp_starts_from_the_posture_asked_for_and_a_bad_one_is_refused(graph, client):
    for start, why in (([0.1] * 3, "start: 16 finite"), ([9.0] * 16, "outside the joint limits")):
        r = client.grasp("power", "demonstrator", 0, start=start, timeout=GRASP_TIMEOUT)
        assert r.status is GraspStatus.REFUSED and why in r.reason, r.reason
    q0 = start_posture(np.random.default_rng(5))  # as the dataset's episodes start
    r = client.grasp("power", "demonstrator", 0, start=q0, timeout=GRASP_TIMEOUT, need=())
    assert r.ok, f"{r.status.value}: {r.reason}\n{graph.node_logs()}"
    t0 = stamp_ns(r.sequence.start.header.stamp)
    before = [q for t, q in client._joints[OTHER] if t < t0]  # s_0, the policy's first state
    assert before and np.degrees(np.abs(before[-1][:N_ARM] - q0[:N_ARM])).max() < 1.0


def test_own_grasp_is_encoded_by_f5_as_offline_and_seen_from_four_perspectives(
    graph, client, graph_run
):
    mind = graph_run.mind()
    s = grasp(client, graph, POWER, SELF, 0, need=("f5", "stsp", "mirror", "expected"))
    T = int(s.end.steps)
    motor = client.motor_sequence(s)
    assert motor.shape == (T, 16)
    assert list(s.final("f5").active) == mind.f5.encode(mind.encoding.motor(motor)).tolist()
    assert (
        list(s.final("expected").active)
        == mind.expected_visual(np.asarray(s.final("f5").active))[1].tolist()
    )
    # the camera sends every step in all four perspectives (training material for bags)
    for p in (0, 90, 180, 270):
        assert s.visual(p).shape == (T, 40)
    assert not np.allclose(s.visual(0), s.visual(180))
    # STSp and the mirror follow the self view (0 deg)
    assert list(s.final("mirror").active) == mind.observe(s.visual(0)).mirror.tolist()


def test_malformed_input_on_every_topic_is_dropped_counted_and_survived(
    graph, client, ros_node, graph_run
):
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Point, PoseStamped
    from mns_msgs.msg import GraspEvent, Keypoints, SparseCode
    from sensor_msgs.msg import JointState

    from mns_ros.ros.qos import EVENTS, STREAM

    names = list(graph_run.encoding().joint_names)
    js = lambda n, p: JointState(name=n, position=p)
    code = lambda area, r, c, active, seq=7: SparseCode(
        area=area, rows=r, cols=c, k=len(active), active=active, sequence_id=seq, step=0
    )
    bad = {  # topic -> (type, [messages]) ; every one malformed in a different way
        "/joint_states": (
            JointState,
            [
                js(names, [0.0] * 15),
                js(names, [float("nan")] + [0.0] * 15),
                js([f"x{i}" for i in range(16)], [0.0] * 16),
            ],
        ),
        "/demonstrator/joint_states": (JointState, [js(names[:3], [0.0] * 3)]),
        "/arm/command": (
            JointState,
            [js(["elbow", "knee"], [0.1, 0.2]), js(["elbow"], [float("inf")]), js(["elbow"], [])],
        ),
        "/demonstrator/arm/command": (JointState, [js(["tail"], [0.0])]),
        "/arm/keypoints": (
            Keypoints,
            [Keypoints(points=[Point()] * 19), Keypoints(points=[Point(x=float("nan"))] * 20)],
        ),
        "/stsp/input": (
            Keypoints,
            [
                Keypoints(retina=[0.0] * 39),
                Keypoints(retina=[float("nan")] * 40),
                Keypoints(retina=[3.0] * 40),
                Keypoints(retina=[0.0] * 40, perspective=45),  # no self view is turned to 45
            ],
        ),
        "/stsp/code": (
            SparseCode,
            [
                code("STSp", 16, 16, list(range(15)) + [300]),
                code("F5", 12, 12, list(range(16))),
                code("STSp", 16, 16, list(range(16)), seq=0),
            ],
        ),
        "/f5/code": (SparseCode, [code("F5", 12, 12, list(range(15)) + [144])]),
        "/f5/mirror": (
            SparseCode,
            [
                code("F5", 12, 12, list(range(15)) + [200]),
                code("F5", 12, 12, list(range(16)), seq=424_242),
            ],
        ),  # never started
        "/arm/object_pose": (PoseStamped, [_pose(0.0, w=0.0)]),  # not a rotation
        "/demonstrator/object_pose": (PoseStamped, [_pose(float("nan"))]),
        "/mns/grasp_event": (
            GraspEvent,
            [
                GraspEvent(phase=GraspEvent.PHASE_END, sequence_id=424_243, steps=3),
                GraspEvent(phase=GraspEvent.PHASE_START, perspective=45, sequence_id=5),
                GraspEvent(  # a valid START, stamped hours ahead of the simulator's clock
                    phase=GraspEvent.PHASE_START,
                    actor=GraspEvent.ACTOR_OTHER,
                    perspective=90,
                    sequence_id=424_244,
                    header=_header(Time(sec=20_000)),
                ),
            ],
        ),
    }
    publishers = {}
    for topic, (msg_type, _) in bad.items():
        publishers[topic] = ros_node.create_publisher(
            msg_type, topic, EVENTS if "event" in topic else STREAM
        )
    missing = client.wait_heard(
        publishers, [s.name for s in GRAPH], 30
    )  # by every node that takes it
    assert not missing, f"the bad messages would not reach every node: {missing}"
    for topic, (_, msgs) in bad.items():
        for m in msgs:
            publishers[topic].publish(m)

    want = {
        "arm_sim": {"unknown_joint_names", "nan", "wrong_length"},
        "cacla_motor": {"wrong_length", "nan", "unknown_joint_names", "bad_quaternion"},
        "f5": {"wrong_length", "nan", "unknown_joint_names", "end_without_start", "bad_event"},
        "camera": {"wrong_length", "nan", "end_without_start", "bad_event", "future_stamp"},
        "stsp": {
            "wrong_length",
            "nan",
            "out_of_range",
            "end_without_start",
            "bad_event",
            "future_stamp",
        },
        "bal_pf": {"code_too_large", "wrong_area", "no_sequence"},
        "stsa": {"code_too_large", "wrong_area", "bad_event", "no_sequence"},
    }
    seen = diagnostics_until(ros_node, want, timeout=30)
    for node, causes in want.items():
        got = {
            k.split("/", 1)[1]
            for k in seen.get(node, {})
            if k.startswith("dropped/") and k != "dropped/total"
        }
        assert causes <= got, f"{node}: counted {sorted(got)}, expected at least {sorted(causes)}"
        assert int(seen[node]["dropped/total"]) >= len(causes)
    # every node still runs (none was started again) and the graph still works
    assert not any("exited" in line for line in graph.lines), graph.lines
    assert all(alive(pid) for pid in graph.pids().values())
    s = grasp(client, graph, PRECISION, OTHER, 270, need=("mirror",), recognitions=("mirror",))
    assert list(s.final("mirror").active) == graph_run.mind().observe(s.visual()).mirror.tolist()


def _pose(x: float, w: float = 1.0):
    from geometry_msgs.msg import PoseStamped

    msg = PoseStamped()
    msg.pose.position.x = x
    msg.pose.orientation.w = w
    return msg


def _header(stamp):
    from std_msgs.msg import Header

    return Header(stamp=stamp)


def test_bal_pf_killed_mid_grasp_is_started_again_and_the_graph_carries_on(
    graph, client, graph_run
):
    before = graph.pids()
    seq = client.request("power", "demonstrator", 180, timeout=30)

    def mirror_codes() -> int:
        s = client.sequences.get(seq)
        return len(s.codes["mirror"]) if s is not None else 0

    assert client.poll(lambda: mirror_codes() >= 2, GRASP_TIMEOUT), (
        "no mirror activity before the kill"
    )
    matched = copy.deepcopy(client.diagnostics)
    assert {"subscribers_total/stsp/code", "subscribers_total/f5/code"} <= set(
        matched["stsp"]
    ) | set(matched["f5"])
    assert "publishers_total/f5/mirror" in matched["stsa"]
    os.kill(before["bal_pf"], signal.SIGKILL)
    m = graph.wait_line(r"node bal_pf exited with status -9; started again: pid (\d+)", 30)
    assert m, graph.lines
    # ... and is matched as the old one was, both ways: it hears STSp and F5, and STSa and
    # this client hear it (the nodes' /diagnostics count their matches)
    missing = client.wait_rejoined("bal_pf", matched, 60)
    assert not missing, f"bal_pf did not rejoin the graph: {missing}"
    assert client.diagnostics["bal_pf"]["pid"] == m[1]
    # the interrupted grasp runs to its end without bal_pf; the next one is seen in full
    assert client.result(seq, GRASP_TIMEOUT, need=("stsp",)).ok
    s = grasp(
        client, graph, SIDE, OTHER, 0, need=("mirror", "stsa"), recognitions=("mirror", "stsa")
    )
    assert list(s.final("mirror").active) == graph_run.mind().observe(s.visual()).mirror.tolist()
    after = graph.pids()
    assert after["bal_pf"] == int(m[1]) != before["bal_pf"]
    assert {n: p for n, p in after.items() if n != "bal_pf"} == {
        n: p for n, p in before.items() if n != "bal_pf"
    }
    assert all(alive(p) for p in after.values())


def test_mns_up_stops_every_node_on_sigterm(graph_run, tmp_path):
    # a namespace of its own: the module's graph may be running on this domain
    with graph_up(tmp_path, graph_run.path, extra=("--namespace", "sigterm")) as up:
        pids = up.pids()
        assert set(pids) == {s.name for s in GRAPH}
        up.proc.send_signal(signal.SIGTERM)
        assert up.proc.wait(30) == 0
        assert up.wait_line(r"mns up: all nodes stopped", 5)
        assert not [n for n, p in pids.items() if alive(p)]
