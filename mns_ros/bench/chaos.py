"""``mns bench chaos``: faults as they come on a real robot, and what each costs a grasp.

The whole graph runs with respawn on. For each of N grasps (the robot's own and the
demonstrator's, random types, placements and perspectives) a driver picks faults at
random: it kills a random node with SIGKILL at a random moment of the grasp, floods a
random input topic with malformed messages (NaN, wrong length, units outside the map,
bad events) or sends one oversized message, sends a stale and a future-stamped message,
and loads both cores with two busy processes. Every grasp then ends in one of three ways:

- ``complete_equal``: the graph said it was complete, and every final (STSp, mirror,
  STSa, the recognitions, and F5 for the robot's own) equals the offline pipeline's on
  the very inputs this client received;
- ``reported_incomplete``: the graph said it was not - a final marked with missing steps,
  the grasp abandoned, or not every final came (the client's timeout);
- ``silently_wrong``: it said complete, and a final differs. Must be 0.

Also: ``crashes`` (a node that died without being killed, or printed a traceback; must
be 0), ``respawns``, ``max_rss_mb`` per node (from /diagnostics), and ``unverified``
(complete grasps whose inputs this client itself lost, so it cannot check them).
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import yaml
from builtin_interfaces.msg import Time
from mns_msgs.msg import GraspEvent, Keypoints

from ..argtypes import positive_float, positive_int
from ..body import GRASPS, PERSPECTIVES
from ..client import GraspStatus, MnsClient
from ..graph import GRAPH, params_key
from ..paths import default_params_file, shipped_run_dir
from ..pipeline.plumbing import plumbing_run
from ..pipeline.rundir import RunDir, RunDirError
from ..ros.dds import apply_loopback
from ..ros.launcher import GraphProcesses, GraphStartError, start_and_wait
from ..ros.procs import start_python, stop
from ..ros.qos import EVENTS, STREAM

FLOODS = (  # (kind, topic)
    ("retina-nan", "stsp/input"),
    ("retina-short", "stsp/input"),
    ("joints-nan", "joint_states"),
    ("code-large", "stsp/code"),
    ("code-large", "f5/mirror"),
    ("event-bad", "mns/grasp_event"),
    ("oversized", "arm/keypoints"),
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--run", metavar="RUN_DIR", help="trained run the nodes load (default: the shipped run)"
    )
    p.add_argument(
        "--grasps", type=positive_int, default=30, metavar="N", help="grasps to run (default 30)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the fault schedule (default 0)")
    p.add_argument(
        "--kill",
        type=float,
        default=0.3,
        metavar="P",
        help="chance per grasp that a random node is killed in it (default 0.3)",
    )
    p.add_argument(
        "--flood",
        type=float,
        default=0.4,
        metavar="P",
        help="chance per grasp of a flood of malformed messages (default 0.4)",
    )
    p.add_argument(
        "--flood-size",
        type=positive_int,
        default=2000,
        metavar="N",
        help="messages per flood (default 2000)",
    )
    p.add_argument(
        "--stamps",
        type=float,
        default=0.4,
        metavar="P",
        help="chance per grasp of a stale and a future stamp (default 0.4)",
    )
    p.add_argument(
        "--load",
        type=float,
        default=0.3,
        metavar="P",
        help="chance per grasp of two CPU-hog processes during it (default 0.3)",
    )
    p.add_argument(
        "--timeout",
        type=positive_float,
        default=45.0,
        metavar="S",
        help="seconds a grasp may take (default 45)",
    )


class Supervisor(threading.Thread):
    """Starts nodes again that exit (respawn); a death not caused by our kill is a crash."""

    def __init__(self, graph: GraphProcesses):
        super().__init__(daemon=True)
        self.graph = graph
        self.lock = threading.Lock()
        self.killed: set[int] = set()
        self.crashes: list[str] = []
        self.respawns = 0
        self.done = threading.Event()

    def pid(self, name: str) -> int:
        with self.lock:
            return self.graph.child(name).proc.pid

    def kill(self, name: str) -> None:
        with self.lock:
            pid = self.graph.child(name).proc.pid
            self.killed.add(pid)
        os.kill(pid, signal.SIGKILL)

    def run(self) -> None:
        while not self.done.wait(0.1):
            with self.lock:
                for c in self.graph.dead():
                    if c.proc.pid not in self.killed:
                        self.crashes.append(c.died())
                    self.graph.start_one(c.spec)
                    self.respawns += 1


def _run_dir(args, tmp: str) -> RunDir:
    path = args.run or shipped_run_dir()
    try:
        if args.run or os.path.isdir(path):
            return RunDir(path).validate()
    except RunDirError as exc:
        raise ValueError(str(exc)) from None
    return plumbing_run(os.path.join(tmp, "run"))


def _params(tmp: str) -> str:
    """The default parameters, the simulator at 4x real time and a quicker motor node."""
    params = yaml.safe_load(open(default_params_file()))
    params[params_key("arm_sim")]["ros__parameters"]["real_time_factor"] = 4.0
    params[params_key("cacla_motor")]["ros__parameters"].update(home_steps=4, hold=0.4)
    path = os.path.join(tmp, "mns.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    return path


class Faults:
    """The faults of one grasp, chosen up front, injected as the grasp unfolds."""

    def __init__(self, rng: random.Random, args):
        self.kill = rng.choice([s.name for s in GRAPH]) if rng.random() < args.kill else None
        self.kill_after = rng.randint(1, 20)  # mirror or F5 codes seen before the kill
        self.flood = rng.choice(FLOODS) if rng.random() < args.flood else None
        self.stamps = rng.random() < args.stamps
        self.load = rng.random() < args.load
        self.done: set[str] = set()

    def names(self) -> list[str]:
        out = [f"kill {self.kill}"] if self.kill else []
        out += [f"flood {self.flood[0]} on {self.flood[1]}"] if self.flood else []
        out += ["stale+future stamps"] if self.stamps else []
        return out + (["cpu load"] if self.load else [])


def _saw_all(client: MnsClient, r) -> bool:
    """Whether this client holds every input step of the grasp (a subscription of its that
    had not matched a respawned publisher yet hears nothing, and no gap shows it)."""
    s = r.sequence
    visual_ok = len(s.visual()) == r.steps
    return visual_ok and (s.actor != 0 or len(client.motor_sequence(s)) == r.steps)


def _check(client: MnsClient, r, mind) -> str | None:
    """What differs between a complete grasp's finals and the offline pipeline's on the
    inputs this client received (None: nothing)."""
    s = r.sequence
    offline = mind.observe(s.visual())
    wrong = []
    for key, want in (("stsp", offline.stsp), ("mirror", offline.mirror), ("stsa", offline.stsa)):
        if key in r.codes and list(r.codes[key]) != want.tolist():
            wrong.append(key)
    if r.recognized.get("mirror") not in (None, GRASPS[offline.grasp_mirror]):
        wrong.append("recognition from mirror")
    if s.actor == 0 and "f5" in r.codes:
        motor = client.motor_sequence(s)
        if (
            len(motor) != r.steps
            or list(r.codes["f5"]) != mind.f5.encode(mind.encoding.motor(motor)).tolist()
        ):
            wrong.append("f5")
    return ", ".join(wrong) or None


def run(args: argparse.Namespace) -> dict:
    for name in ("kill", "flood", "stamps", "load"):
        if not 0.0 <= getattr(args, name) <= 1.0:
            raise ValueError(f"--{name} must be a chance in [0, 1], got {getattr(args, name)}")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    apply_loopback()  # and DDS sockets on loopback (mns_ros.ros.dds)
    rng = random.Random(args.seed)
    out = {
        "grasps": 0,
        "complete_equal": 0,
        "reported_incomplete": 0,
        "silently_wrong": 0,
        "unverified": 0,
        "crashes": 0,
        "respawns": 0,
        "kills": 0,
        "floods": 0,
        "stamp_faults": 0,
        "loaded": 0,
        "statuses": {},
        "max_rss_mb": {},
        "wrong": [],
    }
    with tempfile.TemporaryDirectory(prefix="mns_bench_chaos-") as tmp:
        rd = _run_dir(args, tmp)
        mind = rd.mind()
        graph = GraphProcesses(GRAPH, os.path.join(tmp, "logs"), _params(tmp), run_dir=str(rd.path))
        supervisor = Supervisor(graph)
        hogs: list[subprocess.Popen] = []
        floods: list[subprocess.Popen] = []
        t0 = time.monotonic()
        try:
            with MnsClient(joint_names=mind.encoding.joint_names) as client:
                try:
                    start_and_wait(graph, client.node, 90)
                    client.wait_ready(60)
                except (GraphStartError, RuntimeError) as exc:
                    raise RuntimeError(f"the graph did not come up: {exc}") from None
                supervisor.start()
                events = client.node.create_publisher(
                    GraspEvent, client.topic("mns/grasp_event"), EVENTS
                )
                retina = client.node.create_publisher(Keypoints, client.topic("stsp/input"), STREAM)
                for i in range(args.grasps):
                    faults = Faults(rng, args)
                    _one(
                        client,
                        supervisor,
                        faults,
                        rng,
                        args,
                        mind,
                        out,
                        events,
                        retina,
                        hogs,
                        floods,
                        i,
                    )
                    for n, v in client.diagnostics.items():
                        rss = float(v.get("rss_mb", 0.0))
                        out["max_rss_mb"][n] = max(out["max_rss_mb"].get(n, 0.0), rss)
        finally:
            supervisor.done.set()
            for p in hogs:
                p.kill()
            for p in floods:
                stop(p, grace_s=1.0)
            graph.stop()
        logs = Path(graph.log_dir)
        tracebacks = [f.stem for f in sorted(logs.glob("*.log")) if "Traceback" in f.read_text()]
        out["crashes"] = len(supervisor.crashes) + len(tracebacks)
        out["crash_reasons"] = supervisor.crashes + [f"traceback in {n}.log" for n in tracebacks]
        out["respawns"] = supervisor.respawns
        out["seconds"] = round(time.monotonic() - t0, 1)
        out["run"] = str(rd.path)
    return out


def _one(client, supervisor, faults, rng, args, mind, out, events, retina, hogs, floods, i):
    grasp = rng.randrange(len(GRASPS))
    actor = 0 if rng.random() < 1 / 3 else 1
    view = 0 if actor == 0 else rng.choice(PERSPECTIVES)
    if faults.load:
        hogs[:] = [
            subprocess.Popen(
                [sys.executable, "-c", "while True: pass"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            for _ in range(2)
        ]
        out["loaded"] += 1
    lost_before = dict(client.gaps.lost)
    snapshot = {n: dict(v) for n, v in client.diagnostics.items()}
    t0 = time.monotonic()
    try:
        seq = client.request(grasp, actor, view, timeout=30)
    except RuntimeError:
        seq = None
    out["grasps"] += 1

    def progress() -> int:
        s = client.sequences.get(seq)
        return 0 if s is None else len(s.codes["mirror"]) + len(s.codes["f5"])

    def inject() -> bool:
        seen = progress()
        if faults.flood and "flood" not in faults.done and seen >= 1:
            faults.done.add("flood")
            kind, topic = faults.flood
            count = 1 if kind == "oversized" else args.flood_size
            floods.append(
                start_python(["mns_ros.bench.flood", kind, client.topic(topic), str(count)])
            )
            out["floods"] += 1
        if faults.stamps and "stamps" not in faults.done and seen >= 3:
            faults.done.add("stamps")
            stale = Keypoints(
                actor=actor, perspective=view, sequence_id=seq or 1, step=1, retina=[0.0] * 40
            )
            retina.publish(stale)  # stamped 0: long past
            future = GraspEvent(
                phase=GraspEvent.PHASE_START, actor=1, perspective=90, sequence_id=900_000 + i
            )
            future.header.stamp = Time(sec=50_000)
            events.publish(future)
            out["stamp_faults"] += 1
        if faults.kill and "kill" not in faults.done and seen >= faults.kill_after:
            faults.done.add("kill")
            supervisor.kill(faults.kill)
            out["kills"] += 1
        return False

    r = None
    if seq is not None:
        need = ("stsp", "mirror", "stsa") + (("f5",) if actor == 0 else ())
        client.poll(lambda: inject() or _finished(client, seq, need), args.timeout)
        r = client.result(
            seq, max(0.0, args.timeout - (time.monotonic() - t0)), need, ("mirror", "stsa")
        )
    for p in hogs:
        p.kill()
        p.wait()
    hogs.clear()
    status = r.status.value if r is not None else "refused"
    out["statuses"][status] = out["statuses"].get(status, 0) + 1
    if r is not None and r.status is GraspStatus.COMPLETE:
        lost = {
            t: n - lost_before.get(t, 0)
            for t, n in client.gaps.lost.items()
            if n > lost_before.get(t, 0)
        }
        if lost or not _saw_all(client, r):
            out["unverified"] += 1  # this client's own copy of the inputs is not whole
        else:
            wrong = _check(client, r, mind)
            if wrong:
                out["silently_wrong"] += 1
                out["wrong"].append({"seq": seq, "finals": wrong, "faults": faults.names()})
            else:
                out["complete_equal"] += 1
    else:
        out["reported_incomplete"] += 1
    if faults.kill:  # the next grasp starts once the node is back and matched again
        client.wait_rejoined(faults.kill, snapshot, 60)
    for p in floods:
        stop(p, grace_s=1.0)
    floods.clear()


def _finished(client, seq, need) -> bool:
    s = client.sequences.get(seq)
    if seq in client.abandoned:
        return True
    return s is not None and s.result is not None and all(s.final(k) is not None for k in need)


def rows(r: dict) -> list[tuple[str, str, str]]:
    def ok(b: bool) -> str:
        return "ok" if b else "FAILS"

    out = [
        ("grasps", str(r["grasps"]), ""),
        ("complete and equal to offline", str(r["complete_equal"]), ""),
        ("reported incomplete / abandoned / timed out", str(r["reported_incomplete"]), ""),
        (
            "finals silently wrong",
            str(r["silently_wrong"]),
            f"must be 0: {ok(r['silently_wrong'] == 0)}",
        ),
        ("node crashes", str(r["crashes"]), f"must be 0: {ok(r['crashes'] == 0)}"),
        ("complete but not checkable (this client lost inputs)", str(r["unverified"]), ""),
        (
            "kills / floods / stamp faults / loaded grasps",
            f"{r['kills']} / {r['floods']} / {r['stamp_faults']} / {r['loaded']}",
            "",
        ),
        ("respawns", str(r["respawns"]), ""),
    ]
    out += [(f"max RSS {n}", f"{mb:.0f} MB", "") for n, mb in sorted(r["max_rss_mb"].items())]
    return out + [("seconds", str(r["seconds"]), "")]
