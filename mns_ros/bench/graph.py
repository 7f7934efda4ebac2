"""``mns bench graph``: latency of the live graph and the simulator's real-time factor.

Latency: a keypoints message of the demonstrator (a grasp seen from 90 deg) goes to the
camera node, its retina to STSp, STSp's code to bal_pf, and the resulting /f5/mirror code
comes back - 4 DDS hops through 3 node processes. Messages are sent one at a time and
the time to the mirror code with the same stamp is measured (median, p99). Beside it, in
the same run and alternating in blocks so both see the same machine load: the same 4
hops through 3 bare rclpy relays that publish messages of the same types and sizes
without computing anything (mns_ros.bench._relay) - the floor rclpy and DDS set.

With ``--split`` the same chain also runs across two hosts: camera, stsp and bal_pf in a
"compute" network namespace, the sender in a "robot" one, joined by a veth pair
(mns_ros.ros.netns; DDS over UDP on that link only), so the keypoints and the mirror code
each cross the link once (``split_latency_median_ms``, ``split_latency_p99_ms``).

Real-time factor: the whole graph, with arm_sim free-running (real_time_factor 0) while
the demonstrator grasps back to back; simulated seconds per wall second from /clock.

Floors (issue 6): median <= 5 ms, p99 <= 20 ms, and at most 3x the bare hops.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import rclpy
from geometry_msgs.msg import Point
from mns_msgs.msg import GraspEvent, Keypoints, SparseCode
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock

from ..body import HOME, PERSPECTIVES
from ..client import ClientError, MnsClient
from ..graph import GRAPH, select
from ..paths import default_params_file, shipped_run_dir
from ..pipeline.plumbing import plumbing_run
from ..pipeline.rundir import RunDir, RunDirError
from ..ros.dds import apply_loopback
from ..ros.launcher import GraphProcesses, start_and_wait
from ..ros.netns import NetnsError, TwoHosts
from ..ros.procs import start_python, stop
from ..ros.qos import EVENTS, STREAM
from ..ros.stamps import stamp_ns, time_msg
from ..sim.arm import ArmSim

HOPS = 4
FLOOR_MEDIAN_MS = 5.0
FLOOR_P99_MS = 20.0
FLOOR_RATIO = 3.0
STEP_NS = 80_000_000


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--run",
        metavar="RUN_DIR",
        help="trained run the nodes load (default: the shipped run; "
        "without one, a tiny run made for the bench: the sizes are the thesis's)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=600,
        metavar="N",
        help="latency samples of each chain (default 600)",
    )
    p.add_argument(
        "--seconds",
        type=float,
        default=10.0,
        metavar="S",
        help="seconds the real-time factor is measured over (default 10)",
    )
    p.add_argument(
        "--split",
        action="store_true",
        help="also measure the latency across two hosts (two network namespaces joined "
        "by a veth pair; needs the right to make them, e.g. root)",
    )


def _run_dir(args, tmp: str):

    path = args.run or shipped_run_dir()
    if args.run or os.path.isdir(path):
        return RunDir(path).validate(), "given" if args.run else "shipped"

    return plumbing_run(os.path.join(tmp, "run")), "tiny (made for the bench)"


def _keypoints_track(n: int):
    """(n, 20, 3) keypoints of the demonstrator standing at 90 deg, its arm moving a little
    about its home posture - what the camera sees during an observed grasp."""

    sim = ArmSim(demonstrator=True)
    sim.set_perspective(90.0)
    sim.reset(HOME)
    rng = np.random.default_rng(0)
    out = []
    for _i in range(n):
        sim.set_posture(HOME + rng.normal(0, 0.03, 16) * (np.arange(16) < 7), "other")
        out.append(sim.keypoints("other"))
    return np.array(out)


def _percentile(values, q):

    return float(np.percentile(np.asarray(values), q))


class Chain:
    """Sends keypoints into a chain and times the answer with the same stamp."""

    def __init__(self, node, executor, topic_in: str, topic_out: str, events: bool):

        self.node, self.executor = node, executor
        self.pub = node.create_publisher(Keypoints, topic_in, STREAM)
        self.pub_event = (
            node.create_publisher(GraspEvent, "/mns/grasp_event", EVENTS) if events else None
        )
        self.sub = node.create_subscription(SparseCode, topic_out, self._on_answer, STREAM)
        self.answers: dict[int, float] = {}
        self.latencies: list[float] = []
        self.t_ns = 0
        self.seq = 0
        self.started = time.monotonic()
        self._Keypoints, self._GraspEvent = Keypoints, GraspEvent

    def _on_answer(self, msg) -> None:
        if not msg.final:
            self.answers[stamp_ns(msg.header.stamp)] = time.perf_counter()

    def connected(self) -> bool:
        return (
            self.pub.get_subscription_count() > 0
            and self.sub.get_publisher_count() > 0
            and (self.pub_event is None or self.pub_event.get_subscription_count() >= 2)
        )

    def _event(self, phase: int, steps: int = 0) -> None:

        if self.pub_event is None:
            return
        ev = self._GraspEvent(
            phase=phase, grasp=1, actor=1, perspective=90, sequence_id=self.seq, steps=steps
        )
        ev.header.stamp = time_msg(self.t_ns if phase == 0 else self.t_ns - STEP_NS)
        self.pub_event.publish(ev)

    def sequence(self, track, record: bool, timeout: float = 5.0) -> None:
        """One grasp sequence: START, one keypoints message per step (each waits for its
        answer), END. Not recording (warm-up), an unanswered step is sent again until the
        whole chain is matched (a message sent before discovery finished is lost)."""
        self.seq += 1
        self.t_ns += 10 * STEP_NS
        self._event(0)
        for points in track:
            while True:
                latency = self._ping(points, timeout if record else 0.5)
                self.t_ns += STEP_NS
                if latency is not None:
                    break
                if record:
                    raise RuntimeError(f"no answer on {self.sub.topic_name} within {timeout:g} s")
                if time.monotonic() - self.started > 60:
                    raise RuntimeError(
                        f"the chain to {self.sub.topic_name} never answered within 60 s"
                    )
            if record:
                self.latencies.append(latency)
        self._event(1, len(track))

    def _ping(self, points, timeout: float) -> float | None:

        msg = self._Keypoints(actor=1, perspective=90, sequence_id=0, step=0)
        msg.header.stamp = time_msg(self.t_ns)
        msg.header.frame_id = "world"
        msg.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in points]
        sent = time.perf_counter()
        self.pub.publish(msg)
        deadline = sent + timeout
        while self.t_ns not in self.answers and time.perf_counter() < deadline:
            self.executor.spin_once(timeout_sec=0.001)
        got = self.answers.pop(self.t_ns, None)
        return None if got is None else (got - sent) * 1000.0


def _latency(args, rd, tmp: str) -> dict:

    graph = GraphProcesses(
        select(["camera", "stsp", "bal_pf"]),
        os.path.join(tmp, "logs"),
        default_params_file(),
        run_dir=str(rd.path),
    )  # defaults: pictures on
    relays = []
    rclpy.init()
    node = rclpy.create_node(f"_mns_bench_graph_{os.getpid()}")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        start_and_wait(graph, node, 90.0)
        for a, b, kind in (
            ("/bench/keypoints", "/bench/retina", "retina"),
            ("/bench/retina", "/bench/code", "code"),
            ("/bench/code", "/bench/mirror", "mirror"),
        ):
            relays.append(start_python(["mns_ros.bench._relay", a, b, kind]))
        chains = {
            "graph": Chain(node, executor, "/arm/keypoints", "/f5/mirror", events=True),
            "bare": Chain(node, executor, "/bench/keypoints", "/bench/mirror", events=False),
        }
        deadline = time.monotonic() + 60
        while not all(c.connected() for c in chains.values()):
            if time.monotonic() > deadline:
                raise RuntimeError("the latency chains did not connect within 60 s")
            executor.spin_once(timeout_sec=0.05)
        track = _keypoints_track(30)
        for c in chains.values():  # warm-up: discovery settles, caches fill
            c.sequence(track, record=False)
        while min(len(c.latencies) for c in chains.values()) < args.samples:
            for c in chains.values():
                c.sequence(track, record=True)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        for r in relays:
            stop(r)
        graph.stop()
    g, b = chains["graph"].latencies, chains["bare"].latencies
    return dict(
        latency_median_ms=_percentile(g, 50),
        latency_p99_ms=_percentile(g, 99),
        bare_median_ms=_percentile(b, 50),
        bare_p99_ms=_percentile(b, 99),
        samples=len(g),
    )


def _split_latency(args, rd, tmp: str) -> dict:
    """The latency chain with the sender on the robot host and the nodes on the compute
    host (see the module's docstring)."""
    try:
        hosts = TwoHosts().__enter__()
    except NetnsError as exc:
        raise RuntimeError(f"--split: {exc}") from None
    env = hosts.env()
    graph = GraphProcesses(
        select(["camera", "stsp", "bal_pf"]),
        os.path.join(tmp, "logs-split"),
        default_params_file(),
        run_dir=str(rd.path),
        env=env,
        wrap=lambda spec, argv: hosts.wrap("compute", argv),
    )
    probe = None
    try:
        graph.start()
        argv = [sys.executable, "-m", "mns_ros.bench._split_probe", str(args.samples)]
        probe = subprocess.Popen(
            hosts.wrap("robot", argv),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        out, err = probe.communicate(timeout=600)
        dead = graph.dead()
        if probe.returncode != 0 or dead:
            why = dead[0].died() if dead else (err.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"--split: {why}")
        latencies = json.loads(out.strip().splitlines()[-1])["latencies_ms"]
    finally:
        if probe is not None:
            stop(probe)
        graph.stop()
        hosts.remove()
    return dict(
        split_latency_median_ms=_percentile(latencies, 50),
        split_latency_p99_ms=_percentile(latencies, 99),
        split_samples=len(latencies),
    )


def _realtime(args, rd, tmp: str) -> dict:
    overrides = {"arm_sim": {"real_time_factor": 0.0}}
    graph = GraphProcesses(
        GRAPH, os.path.join(tmp, "logs-rtf"), default_params_file(), overrides, run_dir=str(rd.path)
    )
    rclpy.init()
    node = rclpy.create_node(f"_mns_bench_rtf_{os.getpid()}")
    clock: list[tuple[float, float]] = []
    node.create_subscription(
        Clock,
        "/clock",
        lambda m: clock.append((time.perf_counter(), m.clock.sec + m.clock.nanosec * 1e-9)),
        STREAM,
    )
    grasps = 0
    try:
        start_and_wait(graph, node, 90.0)
        client = MnsClient(node=node, joint_names=rd.encoding().joint_names)
        try:
            client.wait_ready(60)
        except ClientError as exc:
            raise RuntimeError(str(exc)) from None
        clock.clear()
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < args.seconds:
            p = PERSPECTIVES[grasps % 4]
            client.grasp(grasps % 3, "demonstrator", p, timeout=60, need=(), recognitions=())
            grasps += 1
        dead = graph.dead()
        if dead:
            raise RuntimeError(
                f"node {dead[0].spec.name} exited during the measurement (log: {dead[0].log_path})"
            )
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        graph.stop()
    (w0, s0), (w1, s1) = clock[0], clock[-1]
    return dict(realtime_factor=(s1 - s0) / (w1 - w0), rtf_grasps=grasps, rtf_seconds=w1 - w0)


def run(args: argparse.Namespace) -> dict:
    if args.samples < 10 or args.seconds <= 0:
        raise ValueError("--samples must be >= 10 and --seconds > 0")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    apply_loopback()  # and DDS sockets on loopback (mns_ros.ros.dds)
    with tempfile.TemporaryDirectory(prefix="mns_bench_graph-") as tmp:
        try:
            rd, which = _run_dir(args, tmp)
        except RunDirError as exc:
            raise ValueError(str(exc)) from None
        result = _latency(args, rd, tmp)
        if args.split:
            result.update(_split_latency(args, rd, tmp))
        result.update(_realtime(args, rd, tmp))
    result.update(
        hops=HOPS,
        run=which,
        ratio_median=result["latency_median_ms"] / result["bare_median_ms"],
        ratio_p99=result["latency_p99_ms"] / result["bare_p99_ms"],
        floors=dict(median_ms=FLOOR_MEDIAN_MS, p99_ms=FLOOR_P99_MS, ratio=FLOOR_RATIO),
    )
    result["meets_floors"] = bool(
        result["latency_median_ms"] <= FLOOR_MEDIAN_MS
        and result["latency_p99_ms"] <= FLOOR_P99_MS
        and result["ratio_median"] <= FLOOR_RATIO
        and result["ratio_p99"] <= FLOOR_RATIO
    )
    return result


def rows(r: dict) -> list[tuple[str, str, str]]:
    ok = lambda b: "ok" if b else "BELOW FLOOR"
    out = [
        (
            "latency median (keypoints -> /f5/mirror)",
            f"{r['latency_median_ms']:.2f} ms",
            f"floor {FLOOR_MEDIAN_MS:g} ms: {ok(r['latency_median_ms'] <= FLOOR_MEDIAN_MS)}",
        ),
        (
            "latency p99",
            f"{r['latency_p99_ms']:.2f} ms",
            f"floor {FLOOR_P99_MS:g} ms: {ok(r['latency_p99_ms'] <= FLOOR_P99_MS)}",
        ),
        (f"bare rclpy, {r['hops']} hops: median", f"{r['bare_median_ms']:.2f} ms", ""),
        ("bare rclpy p99", f"{r['bare_p99_ms']:.2f} ms", ""),
        (
            "graph / bare: median",
            f"{r['ratio_median']:.2f}x",
            f"floor {FLOOR_RATIO:g}x: {ok(r['ratio_median'] <= FLOOR_RATIO)}",
        ),
        (
            "graph / bare: p99",
            f"{r['ratio_p99']:.2f}x",
            f"floor {FLOOR_RATIO:g}x: {ok(r['ratio_p99'] <= FLOOR_RATIO)}",
        ),
        ("samples per chain", str(r["samples"]), ""),
    ]
    if "split_latency_median_ms" in r:
        out += [
            (
                "across two hosts: median",
                f"{r['split_latency_median_ms']:.2f} ms",
                "robot -> compute (camera, stsp, bal_pf) -> robot over a veth link, UDP",
            ),
            ("across two hosts: p99", f"{r['split_latency_p99_ms']:.2f} ms", ""),
        ]
    return out + [
        (
            "simulator real-time factor, whole graph",
            f"{r['realtime_factor']:.2f}",
            f"arm_sim free-running, {r['rtf_grasps']} observed grasps in {r['rtf_seconds']:.1f} s",
        ),
        ("run", r["run"], ""),
    ]
