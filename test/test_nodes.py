"""The nodes' pieces without a running graph: a bad parameter or a damaged run stops a node
at start-up with one line naming it; the camera projects exactly as the dataset was made;
commands by joint name; the gate starts a new timeline when time goes back; the motor node
asks again for a placement left unanswered and reports a grasp it gives up."""

from __future__ import annotations

import random
import shutil
import signal
import subprocess
import sys
import time

import pytest
from geometry_msgs.msg import Point
from helpers import client_of, wait_for
from sensor_msgs.msg import JointState

from mns_ros.client import ClientError, GraspStatus

pytestmark = pytest.mark.graph


def node_argv(executable: str, *params: str) -> list[str]:
    argv = [sys.executable, "-m", "mns_ros.nodes", executable, "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return argv


def test_bad_parameters_and_damaged_runs_stop_a_node_naming_what_is_wrong(
    graph_run, tmp_path, processes
):
    damaged = tmp_path / "damaged"
    shutil.copytree(graph_run.path, damaged)
    (damaged / "pf_bal.npz").unlink()
    run = f"run_dir:={graph_run.path}"
    cases = [  # (node, parameters, what stderr must say)
        ("msom", ["area:=V1", run], "parameter 'area' = 'V1': allowed one of F5, STSp"),
        (
            "msom",
            ["image_scale:=0", run],
            "parameter 'image_scale' is out of range: allowed 1 .. 64",
        ),
        (
            "msom",
            ["end_timeout:=fast", run],
            "parameter 'end_timeout' must be a floating-point number",
        ),
        (
            "bal_pf",
            ["run_dir:=/nonexistent/run"],
            "parameter 'run_dir' = '/nonexistent/run': no such directory /nonexistent/run; "
            "allowed: ",
        ),
        ("bal_pf", [f"run_dir:={damaged}"], "missing pf_bal.npz (the PF BAL net)"),
        (
            "arm_sim",
            ["real_time_factor:=-1.0"],
            "parameter 'real_time_factor' is out of range: allowed 0.0 .. 1000.0",
        ),
        (
            "cacla_motor",
            ["policy:=/nonexistent/executive.npz", run],
            "executive policy /nonexistent/executive.npz",
        ),
        ("stsa", ["recognize_from:=ears", run], "allowed one of mirror, stsa, both"),
    ]
    procs = [
        (
            c,
            processes(
                *node_argv(c[0], *c[1]), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
            ),
        )
        for c in cases
    ]  # in parallel: each start imports rclpy
    for (node, params, says), proc in procs:
        try:
            out, err = proc.communicate(timeout=90)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{node} {params} did not exit after failing to start")
        assert proc.returncode == 2, (node, params, err)
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1 and "cannot start:" in lines[0] and says in lines[0], (
            node,
            params,
            err,
        )
        assert "Traceback" not in err


def test_graph_commands_reject_bad_invocations_in_one_line(mns, tmp_path):
    for args, says in [
        (("up", "--run", str(tmp_path / "none")), "not a run directory"),
        (("up", "--only", "f5,v1"), "unknown node v1"),
        (("demo", "--instances", "-1"), "--instances must be >= 0"),
        (("demo", "--run", str(tmp_path / "none")), "not a run directory"),
        (("bench", "graph", "--samples", "3"), "--samples must be >= 10"),
        (("play", str(tmp_path), "--wait-for-nodes", "v1"), "unknown node 'v1'"),
    ]:
        out = mns(*args)
        assert out.returncode == 2 and out.stderr.count("\n") == 1 and says in out.stderr, (
            args,
            out.stderr,
        )


def test_arm_sim_clock_follows_the_steps_and_its_services(processes, ros_node):
    """/clock advances one control step (80 ms) per mj_step batch and only then; ~/step
    while paused, ~/reset back to zero; ~/place_object checks reach and places for the
    demonstrator where it stands."""
    from mns_msgs.srv import PlaceObject, StepSim
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import SetBool, Trigger

    from mns_ros.ros.qos import STREAM

    processes(*node_argv("arm_sim", "start_paused:=true"))
    spin = lambda: ros_node.executor_for_test.spin_once(timeout_sec=0.02)
    clock, joints = [], []
    ros_node.create_subscription(
        Clock, "/clock", lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec), STREAM
    )
    ros_node.create_subscription(JointState, "/joint_states", lambda m: joints.append(m), STREAM)
    clients = {
        n: ros_node.create_client(t, f"/arm_sim/{n}")
        for n, t in (
            ("step", StepSim),
            ("reset", Trigger),
            ("pause", SetBool),
            ("place_object", PlaceObject),
        )
    }

    def spin_until(condition, what: str, timeout: float = 60.0) -> None:
        # by the clock, not by a count of spins: spin_once returns after any one callback
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, what
            spin()

    def call(name, request):
        spin_until(clients[name].service_is_ready, f"no /arm_sim/{name}")
        future = clients[name].call_async(request)
        spin_until(future.done, f"/arm_sim/{name} did not answer")
        return future.result()

    res = call("step", StepSim.Request(steps=5))
    assert res.success and res.sim_time.nanosec == 400_000_000
    spin_until(
        lambda: len(clock) >= 5 and len(joints) >= 5, "no /clock and /joint_states of the 5 steps"
    )
    assert clock[-5:] == [80_000_000 * k for k in range(1, 6)]  # one message per control step
    n = len(clock)
    settle = time.monotonic() + 0.5  # paused: time stands still
    while time.monotonic() < settle:
        spin()
    assert len(clock) == n
    assert (
        set(joints[-1].name) >= {"shoulder_pitch", "elbow", "pinky"}
        and len(joints[-1].position) == 16
    )
    assert not call(
        "place_object", PlaceObject.Request(grasp=0, position=Point(x=0.5, y=0.5))
    ).success
    far = call("place_object", PlaceObject.Request(grasp=9))
    assert not far.success and "grasp 9" in far.message
    ok = call(
        "place_object",
        PlaceObject.Request(grasp=2, actor=1, perspective=90, position=Point(x=-0.27, y=0.11)),
    )
    assert ok.success, ok.message
    assert call("pause", SetBool.Request(data=False)).success
    assert not call("step", StepSim.Request(steps=1)).success  # running: pause first
    assert call("reset", Trigger.Request()).success
    assert call("pause", SetBool.Request(data=True)).success
    spin_until(lambda: 0 in clock[n:], "no /clock of zero after ~/reset")  # reset: back to zero


def arm_and_motor(graph_run, processes, ros_node, *motor_params: str):
    """arm_sim at 4x real time and cacla_motor with ``motor_params``; a client of them."""
    processes(*node_argv("arm_sim", "real_time_factor:=4.0"))
    processes(
        *node_argv("cacla_motor", f"run_dir:={graph_run.path}", "home_steps:=2", *motor_params)
    )
    client = client_of(ros_node, graph_run)
    client.wait_ready(60, nodes=["arm_sim", "cacla_motor"])
    return client


def test_without_the_simulator_a_grasp_request_is_refused_naming_it(graph_run, processes, ros_node):
    """A motor node with no joint states refuses (asked again until the timeout, as a motor
    node just started would soon have them) and says where it expected them."""
    processes(*node_argv("cacla_motor", f"run_dir:={graph_run.path}"))
    client = client_of(ros_node, graph_run)
    assert client.poll(client.motor_client.service_is_ready, 60)
    with pytest.raises(ClientError) as refused:
        client.request("power", "robot", timeout=1.0)
    assert str(refused.value) == (
        "cacla_motor refused the grasp: no joint states of the robot yet on "
        "joint_states (is arm_sim running?)"
    )


def test_a_grasp_the_motor_node_gives_up_is_reported_with_its_reason(
    graph_run, processes, ros_node
):
    """Without the simulator's PlaceObject service the motor node abandons the grasp; the
    client (as mns demo) hears why on /rosout instead of waiting for a RESULT."""
    client = arm_and_motor(
        graph_run,
        processes,
        ros_node,
        "place_object_service:=/nowhere/place_object",
        "service_timeout:=0.5",
    )
    r = client.grasp("power", timeout=60)  # asked again until cacla_motor has joint states
    assert r.status is GraspStatus.ABANDONED, (r.status, r.reason)
    assert r.reason == "no /nowhere/place_object service (is arm_sim running?)"
    assert r.sequence is None or r.sequence.start is None  # no START went out


def test_an_unanswered_placement_is_asked_again(graph_run, processes, ros_node):
    """A PlaceObject reply lost on the way (here: a server that answers its first request
    only after the second came, too late to count) does not lose the grasp: cacla_motor
    sends the request again and goes on with the answer to the second. The object is never
    really placed here, so the grasp then stops at the pose check, which says so."""
    from mns_msgs.srv import PlaceObject
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.task import Future

    requests, first_may_answer = [], Future()

    async def place(request, response):
        requests.append(request)
        if len(requests) == 1:
            await first_may_answer  # the first reply is held back ...
        elif not first_may_answer.done():
            first_may_answer.set_result(True)  # ... until the request came again
        response.success, response.message = True, "placed (test server)"
        return response

    # reentrant: the held-back first request must not keep the second (or anything else
    # of this node) from being served
    ros_node.create_service(
        PlaceObject, "/test/place_object", place, callback_group=ReentrantCallbackGroup()
    )
    client = arm_and_motor(
        graph_run,
        processes,
        ros_node,
        "place_object_service:=/test/place_object",
        "service_retry:=0.5",
        "service_timeout:=3.0",
    )
    r = client.grasp("precision", timeout=60)
    assert r.status is GraspStatus.ABANDONED, (r.status, r.reason)
    assert len(requests) >= 2 and all(r.grasp == 2 for r in requests)
    assert requests[0].position.x == requests[1].position.x and list(requests[0].size) == list(
        requests[1].size
    )
    assert r.reason == "no pose of the placed object on arm/object_pose within 3 s"


def test_arm_sim_stops_cleanly_on_sigterm_whenever_it_comes(processes, tmp_path):
    """Free-running (a timer publishing all the time), arm_sim is stopped at a random moment
    five times: it exits 0 every time and never prints a traceback (a timer that published
    on the dead context used to)."""
    rng = random.Random(0)
    for i in range(5):
        log = tmp_path / f"arm_sim{i}.log"
        proc = processes(
            *node_argv("arm_sim", "real_time_factor:=0.0"),
            stdout=open(log, "w"),
            stderr=subprocess.STDOUT,
        )
        assert wait_for(lambda log=log: "MuJoCo scene" in log.read_text(), 60), log.read_text()
        wait_for(lambda: False, rng.uniform(0.0, 0.5))  # a random moment of its loop
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(30) == 0, log.read_text()
        assert "Traceback" not in log.read_text() and "RCLError" not in log.read_text()
