"""The graph in the field (issue 14): faults as they arrive on a real robot never make a
silently wrong final code. A grasp cut off by the motor node dying ends in every node
without a final; one oversized, stale or future-stamped message spoils nothing; a flood
of malformed input leaves finals that are right or say they are incomplete; grasps under
full CPU load come out complete and equal to the offline pipeline's."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from helpers import client_of, fast_params, graph_up, wait_for
from mns_msgs.msg import GraspEvent, Keypoints

from mns_ros.body import GRASPS
from mns_ros.client import GraspStatus
from mns_ros.graph import GRAPH
from mns_ros.ros.qos import EVENTS, STREAM

pytestmark = [pytest.mark.graph, pytest.mark.slow]

GRASP_TIMEOUT = 120.0
OBSERVED = ("stsp", "mirror", "stsa")


@pytest.fixture(scope="module")
def graph(graph_run, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("field")
    with graph_up(tmp, graph_run.path, params=fast_params(tmp), respawn=True) as up:
        yield up


@pytest.fixture
def client(ros_node, graph_run, graph):
    c = client_of(ros_node, graph_run)
    c.wait_ready(60)
    return c


def values(client, node: str) -> dict[str, str]:
    return client.diagnostics.get(node, {})


def count(client, node: str, key: str) -> int:
    return int(values(client, node).get(key, "0"))


def assert_equals_offline(r, mind):
    """A complete grasp's finals are the offline pipeline's on the very inputs."""
    assert r.status is GraspStatus.COMPLETE, (r.status, r.reason)
    s = r.sequence
    offline = mind.observe(s.visual())
    assert list(r.mirror) == offline.mirror.tolist()
    assert list(r.codes["stsp"]) == offline.stsp.tolist()
    assert list(r.codes["stsa"]) == offline.stsa.tolist()
    assert GRASPS.index(r.recognized["mirror"]) == offline.grasp_mirror


def own_f5_equals_offline(client, r, mind):
    motor = client.motor_sequence(r.sequence)
    assert len(motor) == r.steps
    assert list(r.codes["f5"]) == mind.f5.encode(mind.encoding.motor(motor)).tolist()


def test_a_grasp_cut_off_by_the_motor_node_dying_ends_everywhere_without_a_final(
    graph, client, graph_run
):
    before = graph.pids()
    seq = client.request("side", "robot", timeout=30)
    assert client.poll(
        lambda: (
            len(client.sequences.get(seq).codes["f5"]) >= 3 if seq in client.sequences else False
        ),
        GRASP_TIMEOUT,
    )
    snapshot = {n: dict(v) for n, v in client.diagnostics.items()}
    os.kill(before["cacla_motor"], signal.SIGKILL)
    assert graph.wait_line(r"node cacla_motor exited with status -9; started again", 30)
    assert not client.wait_rejoined("cacla_motor", snapshot, 60)
    # the idle arm goes on moving nothing; the next grasp starts: the cut-off one is over
    r = client.grasp("power", timeout=GRASP_TIMEOUT, need=("f5", "stsp", "mirror"))
    assert r.ok, r.reason
    own_f5_equals_offline(client, r, graph_run.mind())
    dead = client.sequences[seq]
    assert dead.end is None and not [c for k in dead.codes for c in dead.codes[k] if c.final]
    assert client.poll(
        lambda: all(count(client, n, "sequences_abandoned") >= 1 for n in ("f5", "camera", "stsp")),
        10,
    ), client.diagnostics
    for n in ("f5", "camera", "stsp"):  # and what they hold is bounded
        assert int(values(client, n)["inputs/held"]) <= 512 + 8 * 400


def test_one_oversized_message_costs_nothing_but_its_drop(graph, client, ros_node, graph_run):
    pub = ros_node.create_publisher(Keypoints, "/arm/keypoints", STREAM)
    assert not client.wait_heard({"/arm/keypoints": pub}, ["camera"], 30)
    seq = client.request("precision", "demonstrator", 90, timeout=30)
    assert client.poll(lambda: seq in client.sequences and client.sequences[seq].start, 60)
    huge = Keypoints(actor=1, perspective=90, points=[Point(x=0.1)] * 1_000_000)  # 24 MB
    pub.publish(huge)
    r = client.result(seq, GRASP_TIMEOUT, OBSERVED, ("mirror", "stsa"))
    assert_equals_offline(r, graph_run.mind())
    assert client.poll(lambda: count(client, "camera", "dropped/oversized") >= 1, 10)


def test_a_future_start_and_a_stale_input_spoil_nothing(graph, client, ros_node, graph_run):
    events = ros_node.create_publisher(GraspEvent, "/mns/grasp_event", EVENTS)
    retina = ros_node.create_publisher(Keypoints, "/stsp/input", STREAM)
    assert not client.wait_heard(
        {"/mns/grasp_event": events, "/stsp/input": retina}, [s.name for s in GRAPH], 30
    )
    future = GraspEvent(phase=GraspEvent.PHASE_START, actor=1, perspective=180, sequence_id=77)
    future.header.stamp = Time(sec=20_000)
    events.publish(future)
    assert client.poll(lambda: count(client, "stsp", "dropped/future_stamp") >= 1, 20)
    seq = client.request("side", "demonstrator", 180, timeout=30)
    assert client.poll(
        lambda: seq in client.sequences and len(client.sequences[seq].codes["stsp"]) >= 3,
        GRASP_TIMEOUT,
    )
    stale = Keypoints(actor=1, perspective=180, sequence_id=seq, step=2, retina=[0.0] * 40)
    retina.publish(stale)  # stamp 0, in the middle of the grasp
    r = client.result(seq, GRASP_TIMEOUT, OBSERVED, ("mirror", "stsa"))
    assert_equals_offline(r, graph_run.mind())  # the first step was not lost, nothing reset
    assert client.poll(lambda: count(client, "stsp", "dropped/stale_stamp") >= 1, 10)
    assert count(client, "stsp", "time_resets") == 0


def test_a_flood_of_malformed_input_leaves_finals_right_or_marked(
    graph, client, graph_run, processes, tmp_path
):
    n = 3000
    seq = client.request("power", "demonstrator", 90, timeout=30)
    assert client.poll(lambda: seq in client.sequences and client.sequences[seq].start, 60)
    dropped0 = count(client, "stsp", "dropped/nan")
    log = open(tmp_path / "flood.log", "w")
    flood = processes(
        sys.executable,
        "-m",
        "mns_ros.bench.flood",
        "retina-nan",
        "/stsp/input",
        str(n),
        "--reader",
        "stsp",
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    r = client.result(seq, GRASP_TIMEOUT, OBSERVED, ("mirror", "stsa"))
    assert flood.wait(120) == 0, (tmp_path / "flood.log").read_text()
    camera = client.gaps.lost.get("/stsp/input", 0)
    if r.status is GraspStatus.COMPLETE and camera == 0:
        assert_equals_offline(r, graph_run.mind())  # complete: it is the true code
    else:  # or it says it lacks inputs
        assert r.status is GraspStatus.INCOMPLETE or camera, (r.status, r.reason)

    # every flooded message is accounted for: dropped and counted, or counted lost
    def accounted():
        v = values(client, "stsp")
        return (
            int(v.get("dropped/nan", 0)) - dropped0 + int(v.get("lost/stsp/input", 0))
        ) >= 0.95 * n

    assert wait_for(accounted, 30, node=client.node), values(client, "stsp")


def test_grasps_under_full_cpu_load_are_complete_and_equal_offline(
    graph, client, graph_run, processes
):
    mind = graph_run.mind()
    hogs = [processes(sys.executable, "-c", "while True: pass") for _ in range(2)]
    try:
        for grasp, actor, view in (
            ("power", "robot", 0),
            ("side", "demonstrator", 270),
            ("precision", "robot", 0),
            ("power", "demonstrator", 0),
            ("side", "robot", 0),
            ("precision", "demonstrator", 180),
        ):
            r = client.grasp(grasp, actor, view, timeout=GRASP_TIMEOUT)
            assert r.status is GraspStatus.COMPLETE, (grasp, actor, view, r.reason)
            assert not client.gaps.lost, client.gaps.lost  # this client missed nothing either
            assert_equals_offline(r, mind)
            if actor == "robot":
                own_f5_equals_offline(client, r, mind)
            for p in (0, 90, 180, 270) if actor == "robot" else (view,):
                assert len(r.sequence.visual(p)) == r.steps
    finally:
        for h in hogs:
            h.kill()
