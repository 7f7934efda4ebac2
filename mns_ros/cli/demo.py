"""``mns demo``: the main job on embedded defaults.

1. The graph comes up (every node its own process, as ``mns up``) with the shipped run,
   or with a run trained afresh by ``mns train --profile quick`` (``--retrain``).
2. The robot performs each grasp type itself: F5 encodes its movement, STSp what it sees
   of its own arm, and BAL evokes an F5 code from the sight alone (the mirror code).
3. The demonstrator performs held-out grasps (instances the run never trained on, at
   their recorded placements) seen from 0, 90, 180 and 270 degrees; the robot only
   watches. Live, per grasp: the step, the overlap of the mirror code with the true motor
   code (what F5 makes of the demonstrator's own movement) and the recognised type.
4. A table of recognition accuracy per perspective. Exit 0 only if the graph ran end to
   end (every grasp gave its final mirror code and recognitions, no node died).

With ``--record BAG`` the graph's topics (RECORD_TOPICS) go into a rosbag2 bag from before
the first grasp to after the last, recorded in a thread of this process
(mns_ros.bags.recorder.BackgroundRecording); the bag is finished at the end, on Ctrl-C and
on SIGTERM. Such a bag replays into a graph without the simulator (docs/BAGS.md) and
trains a run (``mns train --from-bag``).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

from ._errors import CliError

ORDER = 10
PERSPECTIVES = (0, 90, 180, 270)
GRASP_NAMES = ("power", "side", "precision")

# What --record keeps: everything needed to replay the grasps into the model nodes (visual
# input as keypoints and as retina, joint states, grasp events), to drive the simulator
# again (commands, object poses, /clock), to train (mns train --from-bag) and to compare
# (every map's codes, the mirror codes, the recognitions, /diagnostics). Not the activity
# pictures (/f5/activity, ...: about 1 MB/s, recomputable from the codes' activations).
RECORD_TOPICS = (
    "/mns/grasp_event",
    "/clock",
    "/joint_states",
    "/demonstrator/joint_states",
    "/arm/command",
    "/demonstrator/arm/command",
    "/arm/keypoints",
    "/arm/object_pose",
    "/demonstrator/object_pose",
    "/stsp/input",
    "/f5/code",
    "/stsp/code",
    "/f5/mirror",
    "/stsp/expected",
    "/stsa/code",
    "/mns/recognition",
    "/diagnostics",
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="run the main job on embedded defaults",
        description="Bring up the graph, let the robot grasp, let it watch the demonstrator "
        "grasp from four perspectives and show mirror activity live.",
    )
    p.add_argument(
        "--run", metavar="RUN_DIR", help="trained run to load (default: the shipped runs/default)"
    )
    p.add_argument(
        "--retrain",
        action="store_true",
        help="train a run afresh with `mns train --profile quick` and use it",
    )
    p.add_argument(
        "--retrain-out",
        metavar="DIR",
        help="where --retrain writes its run "
        "(default: a new folder in the system's temporary directory)",
    )
    p.add_argument(
        "--own",
        type=int,
        default=1,
        metavar="N",
        help="the robot's own grasps per type, before it watches (default 1)",
    )
    p.add_argument(
        "--instances",
        type=int,
        default=2,
        metavar="N",
        help="held-out instances per grasp type the demonstrator performs, each from all "
        "four perspectives (default 2; 0 = every held-out instance)",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=2.0,
        metavar="R",
        help="simulated seconds per wall second (default 2; 1 = real time)",
    )
    p.add_argument(
        "--log-dir",
        metavar="DIR",
        help="node logs (default: $ROS_LOG_DIR or ~/.ros/log, a folder per demo)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=120.0,
        metavar="S",
        help="seconds one grasp may take before the demo gives up (default 120)",
    )
    p.add_argument(
        "--record",
        metavar="BAG",
        help="record the graph's topics during the grasps into this "
        "new rosbag2 bag (docs/BAGS.md lists the topics)",
    )
    p.add_argument(
        "-s",
        "--storage",
        choices=("mcap", "sqlite3"),
        default=None,
        help="with --record: the bag's storage format (default mcap)",
    )
    p.add_argument("--json", action="store_true", help="print the results as one JSON line last")
    p.add_argument(
        "--figure",
        metavar="PNG",
        help="where the picture of the codes goes (default: mirror_codes.png in the log folder)",
    )
    p.set_defaults(func=run)


# ------------------------------------------------------------------------------ run
def _check_args(args) -> None:
    if args.instances < 0:
        raise CliError(f"--instances must be >= 0, got {args.instances}")
    if args.own < 0:
        raise CliError(f"--own must be >= 0, got {args.own}")
    if args.storage and not args.record:
        raise CliError("--storage needs --record BAG")
    if args.record:
        if os.path.lexists(args.record):
            raise CliError(f"--record {args.record}: exists already; a bag is never written over")
        parent = os.path.dirname(os.path.abspath(args.record))
        if not os.path.isdir(parent):
            raise CliError(f"--record {args.record}: no directory {parent} to create the bag in")
    if not 0.0 < args.rate <= 1000.0:
        raise CliError(f"--rate must be in (0, 1000], got {args.rate:g}")
    if args.run and args.retrain:
        raise CliError("--run and --retrain exclude each other")


def _retrain(args) -> str:
    import subprocess

    out = args.retrain_out or os.path.join(tempfile.mkdtemp(prefix="mns_demo-"), "run")
    mns = os.path.join(os.path.dirname(sys.executable), "mns")
    cmd = [
        mns if os.path.exists(mns) else "mns",
        "train",
        "--profile",
        "quick",
        "--out",
        out,
        "--force",
    ]
    print(f"mns demo: training afresh: {' '.join(cmd[1:])}", flush=True)
    status = subprocess.call(cmd)
    if status != 0:
        raise CliError(f"`mns train --profile quick` failed (exit status {status})", code=1)
    return out


def _run_dir(args):
    from ..nodes._common import shipped_run_dir
    from ..pipeline.rundir import RunDir, RunDirError

    if args.retrain:
        path = _retrain(args)
    elif args.run:
        path = args.run
    else:
        path = shipped_run_dir()
        if not os.path.isdir(path):
            raise CliError(
                f"no shipped run at {path}; `mns demo --retrain` trains one (quick profile), "
                f"or pass --run RUN_DIR"
            )
    try:
        return RunDir(os.path.abspath(path)).validate()
    except RunDirError as exc:
        raise CliError(str(exc)) from None


def plan(rd, instances: int, own: int = 1) -> list[tuple]:
    """The grasps of the demo: (actor, grasp index, perspective, placement or None, label),
    the robot's own first (``own`` rounds of one per type, random placements), then the
    demonstrator's held-out instances, each from every perspective. Placements are the
    held-out rows' recorded ones (dataset metadata), so the demonstrator repeats grasps the
    model never trained on."""
    ds = rd.dataset()
    _, test = rd.split()
    placements = ds.meta.get("placements") or []
    out = [(0, g, 0, None, "own") for _ in range(own) for g in range(len(GRASP_NAMES))]
    chosen = []
    for g in range(len(GRASP_NAMES)):
        rows = [int(r) for r in test if ds.grasp[r] == g]
        chosen += rows[:instances] if instances else rows
    for r in chosen:
        pl = placements[r] if r < len(placements) else None
        placement = (pl["xy"][0], pl["xy"][1], pl["size"], pl["yaw"]) if pl else None
        for p in PERSPECTIVES:
            out.append((1, int(ds.grasp[r]), p, placement, f"held-out #{r}"))
    return out


class Live:
    """One grasp's live line: the step, the mirror code's overlap with the true motor
    code, the recognised type (redrawn in place on a terminal)."""

    def __init__(self, client, mind, tty: bool):
        self.client, self.mind, self.tty = client, mind, tty
        self.seq = None
        self.head = ""
        self.steps = {}  # step -> (overlap, recognised)
        self.last = ""

    def begin(self, seq: int, head: str) -> None:
        self.seq, self.head, self.steps = seq, head, {}

    def true_code(self, s, upto_ns: int | None = None):
        """The F5 code of the acting arm's own movement up to ``upto_ns`` (the whole
        sequence by default): the robot's F5 node for its own grasps, the run's F5 map
        (the same AreaCoder) on the demonstrator's joint states for observed ones."""
        if s.actor == 0 and upto_ns is None:
            f = s.final("f5")
            return None if f is None else list(f.active)
        motor = self.client.motor_sequence(s, upto_ns)
        if len(motor) == 0:
            return None
        return self.mind.f5.encode(self.mind.encoding.motor(motor)).tolist()

    def on_message(self, kind: str, msg) -> None:
        if self.seq is None or getattr(msg, "sequence_id", None) != self.seq:
            return
        s = self.client.sequences.get(self.seq)
        if s is None or s.start is None:
            return
        if kind == "mirror" and not msg.final:
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            true = self.true_code(s, stamp)
            overlap = len(set(msg.active) & set(true)) if true else 0
            self.steps[msg.step] = overlap
            if self.tty:
                rec = [r for r in s.recognitions if r.source == "mirror" and not r.final]
                name = GRASP_NAMES[rec[-1].grasp] if rec else "-"
                line = (
                    f"{self.head}  step {msg.step + 1:>2}  overlap {overlap:>2}/{len(msg.active)}  "
                    f"recognised {name}"
                )
                sys.stdout.write("\r" + line.ljust(len(self.last)))
                sys.stdout.flush()
                self.last = line


def accuracy(rows: list[dict]) -> dict:
    """Per group ('own', '0', '90', '180', '270', 'observed'): grasps, mirror and STSa
    recognition accuracy, mean overlap of the final mirror code with the true motor code."""
    groups = {"own": [r for r in rows if r["actor"] == 0]}
    groups.update(
        {
            str(p): [r for r in rows if r["actor"] == 1 and r["perspective"] == p]
            for p in PERSPECTIVES
        }
    )
    groups["observed"] = [r for r in rows if r["actor"] == 1]
    return {
        name: {
            "grasps": len(rs),
            "mirror": sum(r["mirror_ok"] for r in rs) / len(rs),
            "stsa": sum(r["stsa_ok"] for r in rs) / len(rs),
            "overlap": sum(r["overlap"] for r in rs) / len(rs),
        }
        for name, rs in groups.items()
        if rs
    }


def _summary(rows: list[dict]) -> str:
    lines = [
        f"{'perspective':<13}{'grasps':>7}{'mirror recognised':>20}{'STSa recognised':>18}"
        f"{'mirror overlap':>16}"
    ]
    groups = [("own (0 deg)", [r for r in rows if r["actor"] == 0])]
    groups += [
        (f"{p} deg", [r for r in rows if r["actor"] == 1 and r["perspective"] == p])
        for p in PERSPECTIVES
    ]
    groups.append(("all observed", [r for r in rows if r["actor"] == 1]))
    for name, rs in groups:
        if not rs:
            continue
        n = len(rs)
        m = sum(r["mirror_ok"] for r in rs)
        a = sum(r["stsa_ok"] for r in rs)
        ov = sum(r["overlap"] for r in rs) / n
        k = rs[0]["k"]
        lines.append(
            f"{name:<13}{n:>7}{f'{m}/{n} {100 * m / n:.0f} %':>20}{f'{a}/{n} {100 * a / n:.0f} %':>18}"
            f"{f'{ov:.1f}/{k}':>16}"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    _check_args(args)
    os.environ.setdefault(
        "ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"
    )  # never multicast on the LAN
    t_start = time.monotonic()
    rd = _run_dir(args)
    mind = rd.mind()
    grasps = plan(rd, args.instances, args.own)

    from ..nodes.graph import GRAPH, RUN_DIR_NODES, default_params_file
    from ..ros.cli_node import cli_node
    from ..ros.graph_client import GraphClient
    from ..ros.launcher import GraphProcesses, GraphStartError, start_and_wait
    from .up import default_log_dir, refuse_second_graph

    log_dir = args.log_dir or default_log_dir().replace("mns_up-", "mns_demo-")
    overrides = {s.name: {"run_dir": str(rd.path)} for s in GRAPH if s.name in RUN_DIR_NODES}
    overrides["arm_sim"] = {"real_time_factor": float(args.rate)}
    graph = GraphProcesses(GRAPH, log_dir, default_params_file(), overrides)
    tty = sys.stdout.isatty()
    rows: list[dict] = []
    failures: list[str] = []
    first = None
    recording = None
    recorded = None
    interrupted = False
    print(
        f"mns demo: run {rd.path} ({rd.manifest().get('profile', '?')} profile, dataset "
        f"{rd.dataset().meta.get('source', '?')}); ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')}; "
        f"node logs in {log_dir}",
        flush=True,
    )
    try:
        with cli_node("demo") as node:
            refuse_second_graph(node, GRAPH)
            try:
                start_and_wait(graph, node, 90.0)
            except GraphStartError as exc:
                raise CliError(str(exc), code=1) from None
            client = GraphClient(node, mind.encoding.joint_names)
            missing = client.wait_connected(60)
            if missing:
                raise CliError(
                    f"the graph's topics did not connect within 60 s: {', '.join(missing)}", code=1
                )
            missing = client.wait_matched([s.name for s in GRAPH], 60)  # no START or code missed
            if missing:
                raise CliError(
                    f"the graph's nodes did not all match each other within 60 s: "
                    f"{', '.join(missing)}",
                    code=1,
                )
            print(
                f"graph up after {time.monotonic() - t_start:.1f} s: {len(graph.children)} nodes; "
                f"{len(grasps)} grasps at {args.rate:g}x real time",
                flush=True,
            )
            if args.record:
                recording = _start_recording(args.record, args.storage or "mcap", node, rd)
                missing = client.wait_matched(
                    [s.name for s in GRAPH], 30, also_reading=RECORD_TOPICS
                )
                if missing:  # the recorder hears the nodes; now they must know of it
                    recording.finish()
                    raise CliError(
                        f"--record: the graph's nodes did not match the recorder within 30 s: "
                        f"{', '.join(missing)}",
                        code=1,
                    )
            live = Live(client, mind, tty)
            client.on_message = live.on_message
            section = None
            for actor, g, p, placement, label in grasps:
                if section != actor:
                    section = actor
                    print(
                        "\nthe robot grasps by itself (F5 from its own movement, STSp from its own view):"
                        if actor == 0
                        else "\nthe demonstrator grasps; the robot only watches (held-out instances):",
                        flush=True,
                    )
                row = _one_grasp(
                    client, live, actor, g, p, placement, label, args.timeout, failures
                )
                if row is not None:
                    rows.append(row)
                dead = graph.dead()
                if dead:
                    failures.append(f"node {dead[0].spec.name} exited (log: {dead[0].log_path})")
                    break
            if client.first_mirror_wall is not None:
                first = client.first_mirror_wall - t_start
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if recording is not None:  # before the nodes go: their shutdown is not the demo
            recorded = _finish_recording(recording, failures)
        graph.stop()
    if interrupted:
        print("\nmns demo: interrupted", flush=True)
        if recorded is not None:
            print(recorded["line"], flush=True)
        for failure in failures:
            print(f"mns demo: {failure}", flush=True)
        return 130
    print(
        "\nrecognition of the grasp type from the mirror code (F5 evoked by sight) and from STSa:"
    )
    print(_summary(rows))
    if rows:
        picture = args.figure or os.path.join(log_dir, "mirror_codes.png")
        try:
            figure(rows, picture)
            print(f"\nthe codes as a picture: {picture}")
        except OSError as exc:
            print(f"\n(no picture: {exc})")
    if recorded is not None:
        print(f"\n{recorded['line']}")
    if first is not None:
        print(
            f"\nfirst mirror activity {first:.1f} s after the demo started; whole demo "
            f"{time.monotonic() - t_start:.0f} s"
        )
    if args.json:
        import json

        print(
            json.dumps(
                {
                    "run": str(rd.path),
                    "grasps": rows,
                    "accuracy": accuracy(rows),
                    "first_mirror_s": first,
                    "failures": failures,
                    "bag": None
                    if recorded is None
                    else {k: v for k, v in recorded.items() if k != "line"},
                }
            )
        )
    if failures:
        raise CliError("the graph did not run end to end: " + "; ".join(failures[:3]), code=1)
    return 0


def _start_recording(path: str, storage: str, node, rd):
    """Record RECORD_TOPICS into ``path`` (``storage``: mcap or sqlite3) from now on;
    returns once every topic is recorded from each of its publishers (CliError, exit 1, if
    that does not happen in 30 s)."""
    from ..bags.recorder import BackgroundRecording

    def log(line: str) -> None:  # the per-topic lines would drown the demo
        if line.startswith(("warning", "not recording")):
            print(f"mns demo: recorder: {line}", flush=True)

    recording = BackgroundRecording(
        path,
        RECORD_TOPICS,
        log=log,
        storage=storage,
        custom_data={"mns_ros.recorded_by": "mns demo", "mns_ros.run_dir": str(rd.path)},
    ).start()
    if not recording.wait_ready(30.0):
        if recording.running:
            missing = [t for t in RECORD_TOPICS if node.count_publishers(t) == 0]
            recording.finish()
            raise CliError(
                "--record: the recorder was not receiving every topic after 30 s"
                + (f" (no publisher of {', '.join(missing)})" if missing else ""),
                code=1,
            )
        try:
            recording.finish()
        except (ValueError, RuntimeError) as exc:
            raise CliError(f"--record {path}: {exc}", code=1) from None
    print(f"recording {len(RECORD_TOPICS)} topics to {path} ({storage})", flush=True)
    return recording


def _finish_recording(recording, failures: list[str]) -> dict | None:
    """Finish the bag; what it holds (path, messages, per-topic counts, messages lost on the
    way to the recorder, a line to print). A loss is shown, not a failure: the graph ran."""
    try:
        s = recording.finish()
    except (ValueError, RuntimeError) as exc:
        failures.append(f"the recording {recording.path} failed: {exc}")
        return None
    empty = [t for t in RECORD_TOPICS if not s.counts.get(t)]
    return {
        "path": str(s.path),
        "messages": s.message_count,
        "topics": dict(s.counts),
        "lost": dict(s.lost),
        "line": f"recorded {s.message_count} messages on {len(s.counts)} topics to {s.path} "
        f"(finished; `mns bag info {s.path}`)"
        + (f"; nothing on {', '.join(empty)}" if empty else "")
        + s.lost_line(),
    }


def _one_grasp(client, live, actor, g, p, placement, label, timeout, failures, attempts: int = 2):
    """One grasp, asked again (once by default) if cacla_motor abandons it: the reasons it
    can (the simulator's service not found or not answering in time, no object pose) are
    passing ones, and a demo should not lose a grasp to them. Each abandonment is shown."""
    who = "robot" if actor == 0 else "other"
    head = f"  {who:<5} {GRASP_NAMES[g]:<9} {p:>3} deg  {label:<13}"
    for attempt in range(attempts):
        try:
            seq = client.request(g, actor, p, placement, timeout=30)
        except RuntimeError as exc:
            if not client.node.context.ok():  # Ctrl-C or SIGTERM shut rclpy down meanwhile
                raise KeyboardInterrupt from None
            failures.append(f"{who} {GRASP_NAMES[g]} at {p} deg: {exc}")
            print(f"{head}  not performed: {exc}", flush=True)
            return None
        live.begin(seq, head)
        s = client.wait_done(
            seq,
            timeout,
            need=("stsp", "mirror", "stsa") + (("f5",) if actor == 0 else ()),
            recognitions=("mirror", "stsa"),
        )
        if live.tty and live.last:
            sys.stdout.write("\r" + " " * len(live.last) + "\r")
        live.last = ""
        if s is not None or seq not in client.abandoned or attempt == attempts - 1:
            break
        print(
            f"{head}  abandoned by cacla_motor ({client.abandoned[seq]}); asking again", flush=True
        )
    if s is None:
        got = client.sequences.get(seq)
        if seq in client.abandoned:
            what = f"cacla_motor abandoned it: {client.abandoned[seq]}"
        else:
            what = (
                "no RESULT event"
                if got is None or got.result is None
                else "no final mirror code or recognition"
            ) + f" within {timeout:g} s"
        failures.append(f"sequence {seq} ({who} {GRASP_NAMES[g]} at {p} deg): {what}")
        print(f"{head}  incomplete: {what}", flush=True)
        return None
    mirror = list(s.final("mirror").active)
    true = live.true_code(s)
    overlap = len(set(mirror) & set(true or []))
    rec_m = s.final_recognition("mirror")
    rec_s = s.final_recognition("stsa")
    ok_m, ok_s = rec_m.grasp == g, rec_s.grasp == g
    print(
        f"{head}  {int(s.end.steps):>2} steps  overlap {overlap:>2}/{len(mirror)}  "
        f"mirror: {GRASP_NAMES[rec_m.grasp]:<10}{'ok' if ok_m else '--'}  "
        f"STSa: {GRASP_NAMES[rec_s.grasp]:<10}{'ok' if ok_s else '--'}  "
        f"(grasp {'held' if s.result.success else 'not held'})",
        flush=True,
    )
    return {
        "actor": actor,
        "grasp": g,
        "perspective": p,
        "seq": seq,
        "steps": int(s.end.steps),
        "overlap": overlap,
        "k": len(mirror),
        "mirror_ok": ok_m,
        "stsa_ok": ok_s,
        "success": bool(s.result.success),
        "mirror": [int(u) for u in mirror],
        "motor": [int(u) for u in (true or [])],
        "map": [int(s.final("mirror").rows), int(s.final("mirror").cols)],
        "recognised_mirror": int(rec_m.grasp),
        "recognised_stsa": int(rec_s.grasp),
    }


def figure(rows: list[dict], path: str) -> None:
    """The final mirror code of every grasp on the F5 map beside the true motor code: a
    column per perspective (own grasps first), a row per grasp. Green: unit in both, red:
    evoked by sight only, grey: in the motor code only."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    columns = [("own", [r for r in rows if r["actor"] == 0])]
    columns += [
        (f"seen from {p} deg", [r for r in rows if r["actor"] == 1 and r["perspective"] == p])
        for p in PERSPECTIVES
    ]
    columns = [c for c in columns if c[1]]
    n_rows = max(len(rs) for _, rs in columns)
    fig, axes = plt.subplots(
        n_rows, len(columns), figsize=(2.1 * len(columns), 2.7 * n_rows), squeeze=False
    )
    colours = np.array(
        [[0.97, 0.97, 0.97], [0.75, 0.75, 0.75], [0.85, 0.2, 0.2], [0.15, 0.65, 0.25]]
    )
    for j, (title, rs) in enumerate(columns):
        for i in range(n_rows):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticks([])
            if i >= len(rs):
                ax.axis("off")
                continue
            r = rs[i]
            h, w = r["map"]
            cell = np.zeros(h * w, dtype=int)
            cell[r["motor"]] += 1
            cell[r["mirror"]] += 2
            ax.imshow(colours[cell.reshape(h, w)], interpolation="nearest")
            ok = "ok" if r["mirror_ok"] else "x"
            ax.set_title(
                f"{GRASP_NAMES[r['grasp']]}: {GRASP_NAMES[r['recognised_mirror']]} {ok}\n"
                f"overlap {r['overlap']}/{r['k']}",
                fontsize=7,
            )
            if i == 0:
                ax.set_ylabel("")
        axes[0, j].annotate(title, (0.5, 1.45), xycoords="axes fraction", ha="center", fontsize=9)
    fig.suptitle(
        "final mirror code (F5 evoked by sight) vs the true motor code - green both, "
        "red sight only, grey motor only",
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)
