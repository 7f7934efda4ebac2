"""The main job (``mns demo``) as a library: its plan, one grasp with its live line, the
summary and the picture, and :func:`run_demo`, which brings the graph up (or attaches to
one already running), performs the plan through :class:`~mns_ros.client.MnsClient` and
optionally records a bag.

1. The graph comes up (every node its own process, as ``mns up``) with a trained run.
2. The robot performs each grasp type itself: F5 encodes its movement, STSp what it sees
   of its own arm, and BAL evokes an F5 code from the sight alone (the mirror code).
3. The demonstrator performs held-out grasps (instances the run never trained on, at
   their recorded placements) seen from 0, 90, 180 and 270 degrees; the robot only
   watches. Live, per grasp: the step, the overlap of the mirror code with the true motor
   code (what F5 makes of the demonstrator's own movement) and the recognised type.
4. A table of recognition accuracy per perspective.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..bags.recorder import BackgroundRecording
from ..body import ACTORS, GRASPS, PERSPECTIVES
from ..graph import GRAPH, topics_of
from ..models.metrics import stable_step
from ..paths import default_params_file
from ..pipeline.rundir import RunDir
from ..ros.dds import apply_loopback
from ..ros.launcher import (
    GraphProcesses,
    GraphStartError,
    default_log_dir,
    refuse_second_graph,
    start_and_wait,
)
from .client import ClientError, GraspResult, GraspStatus, MnsClient
from .imitate import imitate
from .imitate import summary as imitation_summary
from .plan import DemoGrasp, Live, plan

__all__ = [
    "DemoError",
    "DemoGrasp",
    "DemoOptions",
    "Live",
    "RECORD_TOPICS",
    "accuracy",
    "figure",
    "plan",
    "run_demo",
    "summary",
]

# What --record keeps: everything needed to replay the grasps into the model nodes, to
# drive the simulator again, to train (mns train --from-bag) and to compare - every topic
# the graph publishes but the activity pictures (recomputable from the codes' activations).
RECORD_TOPICS = tuple(t.name for t in topics_of(record_only=True))


class DemoError(RuntimeError):
    """The demo could not run or did not run end to end; ``code`` is the exit status."""

    def __init__(self, message: str, code: int = 1):
        super().__init__(message)
        self.code = code


@dataclass
class DemoOptions:
    run: RunDir
    own: int = 1
    instances: int = 2
    rate: float = 2.0
    timeout: float = 120.0
    log_dir: str | None = None
    record: str | None = None
    storage: str = "mcap"
    figure: str | None = None
    attach: bool = False
    namespace: str = ""
    imitate: int = 0  # held-out instances per grasp type the robot imitates (0: none)


def _head(g: DemoGrasp) -> str:
    who = "robot" if g.actor == 0 else "other"
    return f"  {who:<5} {GRASPS[g.grasp]:<9} {g.perspective:>3} deg  {g.label:<13}"


def one_grasp(
    client: MnsClient,
    live: Live,
    g: DemoGrasp,
    timeout: float,
    say: Callable[[str], None],
    attempts: int = 2,
) -> tuple[dict | None, str | None]:
    """One grasp, asked again (once by default) if cacla_motor abandons it: the reasons it
    can (the simulator's service not answering in time, no object pose) are passing ones,
    and a demo should not lose a grasp to them. Returns (row, None) or (None, failure)."""
    head = _head(g)
    need = ("stsp", "mirror", "stsa") + (("f5",) if g.actor == 0 else ())
    for attempt in range(attempts):
        try:
            seq = client.request(
                g.grasp, g.actor, g.perspective, g.placement, timeout=30, start=g.start
            )
        except ClientError as exc:
            if not client.node.context.ok():  # Ctrl-C or SIGTERM shut rclpy down meanwhile
                raise KeyboardInterrupt from None
            say(f"{head}  not performed: {exc}")
            return None, f"{ACTORS[g.actor]} {GRASPS[g.grasp]} at {g.perspective} deg: {exc}"
        live.begin(seq, head)
        r = client.result(seq, timeout, need, ("mirror", "stsa"))
        live.clear()
        if r.status is not GraspStatus.ABANDONED or attempt == attempts - 1:
            break
        say(f"{head}  abandoned by cacla_motor ({r.reason}); asking again")
    if not r.ok:
        what = (
            f"cacla_motor abandoned it: {r.reason}"
            if r.status is GraspStatus.ABANDONED
            else r.reason
        )
        say(f"{head}  incomplete: {what}")
        who = "robot" if g.actor == 0 else "other"
        return None, f"sequence {r.seq} ({who} {GRASPS[g.grasp]} at {g.perspective} deg): {what}"
    return _row(r, g, live), None


def _row(r: GraspResult, g: DemoGrasp, live: Live) -> dict:
    s = r.sequence
    mirror = list(r.mirror)
    true = live.true_code(s)
    overlap = len(set(mirror) & set(true or []))
    rec_m, rec_s = GRASPS.index(r.recognized["mirror"]), GRASPS.index(r.recognized["stsa"])
    final_mirror = s.final("mirror")
    right = _right_per_step(s, g.grasp)
    stable = stable_step(right)
    return {
        "actor": g.actor,
        "grasp": g.grasp,
        "perspective": g.perspective,
        "seq": r.seq,
        "steps": r.steps,
        "overlap": overlap,
        "k": len(mirror),
        "mirror_ok": rec_m == g.grasp,
        "stsa_ok": rec_s == g.grasp,
        "success": bool(r.held),
        "mirror": [int(u) for u in mirror],
        "motor": [int(u) for u in (true or [])],
        "map": [int(final_mirror.rows), int(final_mirror.cols)],
        "recognised_mirror": rec_m,
        "recognised_stsa": rec_s,
        "timings": {k: round(v, 3) for k, v in r.timings.items()},
        # early recognition, live: from this step on the mirror recognition stays right
        "stable_step": stable,
        "stable_fraction": None if not right else (stable or len(right)) / len(right),
    }


def _right_per_step(s, grasp: int) -> list[bool]:
    """Was the recognition from the mirror code right after each step (/mns/recognition,
    in step order)?"""
    by_step = {
        int(m.step): int(m.grasp) == grasp
        for m in s.recognitions
        if m.source == "mirror" and not m.final
    }
    return [by_step[k] for k in sorted(by_step)]


def _line(row: dict) -> str:
    ok_m, ok_s = ("ok" if row["mirror_ok"] else "--"), ("ok" if row["stsa_ok"] else "--")
    return (
        f"  {row['steps']:>2} steps  overlap {row['overlap']:>2}/{row['k']}  "
        f"mirror: {GRASPS[row['recognised_mirror']]:<10}{ok_m}  "
        f"STSa: {GRASPS[row['recognised_stsa']]:<10}{ok_s}  "
        f"{_stable(row)}  (grasp {'held' if row['success'] else 'not held'})"
    )


def _stable(row: dict) -> str:
    if row.get("stable_fraction") is None:
        return "right from: -"
    if row["stable_step"] is None:
        return "right from: never"
    return f"right from {100 * row['stable_fraction']:.0f} %"


def groups(rows: list[dict]) -> list[tuple[str, str, list[dict]]]:
    """(key, label, rows): the robot's own grasps, each perspective, all observed."""
    out = [("own", "own (0 deg)", [r for r in rows if r["actor"] == 0])]
    for p in PERSPECTIVES:
        out.append(
            (str(p), f"{p} deg", [r for r in rows if r["actor"] == 1 and r["perspective"] == p])
        )
    out.append(("observed", "all observed", [r for r in rows if r["actor"] == 1]))
    return [g for g in out if g[2]]


def accuracy(rows: list[dict]) -> dict:
    """Per group ('own', '0', '90', '180', '270', 'observed'): grasps, mirror and STSa
    recognition accuracy, mean overlap of the final mirror code with the true motor code."""
    return {
        key: {
            "grasps": len(rs),
            "mirror": sum(r["mirror_ok"] for r in rs) / len(rs),
            "stsa": sum(r["stsa_ok"] for r in rs) / len(rs),
            "overlap": sum(r["overlap"] for r in rs) / len(rs),
            # the mean fraction of the grasp seen when the mirror recognition becomes and
            # stays right (never: all of it, as in mns study)
            "stable_fraction": _mean([r.get("stable_fraction") for r in rs]),
        }
        for key, _, rs in groups(rows)
    }


def _mean(values: list) -> float | None:
    known = [v for v in values if v is not None]
    return sum(known) / len(known) if known else None


def summary(rows: list[dict]) -> str:
    """The accuracy table the demo prints."""
    lines = [
        f"{'perspective':<13}{'grasps':>7}{'mirror recognised':>20}{'STSa recognised':>18}"
        f"{'mirror overlap':>16}{'right from':>12}"
    ]
    acc = accuracy(rows)
    for key, label, rs in groups(rows):
        n, a = len(rs), acc[key]
        m, s = round(a["mirror"] * n), round(a["stsa"] * n)
        cells = (
            f"{m}/{n} {100 * m / n:.0f} %",
            f"{s}/{n} {100 * s / n:.0f} %",
            f"{a['overlap']:.1f}/{rs[0]['k']}",
            "-" if a["stable_fraction"] is None else f"{100 * a['stable_fraction']:.0f} %",
        )
        lines.append(f"{label:<13}{n:>7}{cells[0]:>20}{cells[1]:>18}{cells[2]:>16}{cells[3]:>12}")
    return "\n".join(lines)


def figure(rows: list[dict], path: str) -> None:
    """The final mirror code of every grasp on the F5 map beside the true motor code: a
    column per perspective (own grasps first), a row per grasp. Green: unit in both, red:
    evoked by sight only, grey: in the motor code only."""
    import matplotlib  # noqa: PLC0415 - pictures only when asked for

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    columns = [
        (label if key == "own" else f"seen from {label}", rs)
        for key, label, rs in groups(rows)
        if key != "observed"
    ]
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
                f"{GRASPS[r['grasp']]}: {GRASPS[r['recognised_mirror']]} {ok}\n"
                f"overlap {r['overlap']}/{r['k']}",
                fontsize=7,
            )
        axes[0, j].annotate(title, (0.5, 1.45), xycoords="axes fraction", ha="center", fontsize=9)
    fig.suptitle(
        "final mirror code (F5 evoked by sight) vs the true motor code - green both, "
        "red sight only, grey motor only",
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)


@contextmanager
def graph_session(
    rd: RunDir,
    attach: bool = False,
    namespace: str = "",
    rate: float = 2.0,
    log_dir: str | None = None,
    overrides: dict | None = None,
):
    """A client of a graph that is up and matched: one started here with the run ``rd``
    (stopped when the block ends) or, with ``attach``, the one already running in
    ``namespace``. Yields (client, the GraphProcesses or None). DemoError when the graph
    cannot be brought up or matched."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")  # never the LAN
    apply_loopback()  # and DDS sockets on loopback (mns_ros.ros.dds)
    graph = None
    if not attach:
        over = {"arm_sim": {"real_time_factor": float(rate)}}
        for name, values in (overrides or {}).items():
            over[name] = {**over.get(name, {}), **values}
        graph = GraphProcesses(
            GRAPH,
            log_dir or default_log_dir("mns_demo"),
            default_params_file(),
            over,
            run_dir=str(rd.path),
            namespace=namespace,
        )
    try:
        with MnsClient(namespace, joint_names=rd.encoding().joint_names) as client:
            if graph is not None:
                try:
                    refuse_second_graph(client.node, GRAPH, namespace)
                    start_and_wait(graph, client.node, 90.0)
                except GraphStartError as exc:
                    raise DemoError(str(exc)) from None
            try:
                client.wait_ready(60)  # both ways: no START or code missed
            except ClientError as exc:
                raise DemoError(str(exc)) from None
            yield client, graph
    finally:
        if graph is not None:
            graph.stop()


@dataclass
class DemoOutcome:
    rows: list[dict] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    first_mirror_s: float | None = None
    seconds: float = 0.0
    recorded: dict | None = None
    interrupted: bool = False
    log_dir: str = ""
    picture: str | None = None
    recording: BackgroundRecording | None = None
    imitation: dict | None = None


def run_demo(opt: DemoOptions, say: Callable[[str], None] = print) -> DemoOutcome:
    """Bring the graph up (unless ``opt.attach``), perform the plan, return what happened.
    DemoError (exit 1) when the graph cannot be brought up or matched."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")  # never the LAN
    apply_loopback()  # and DDS sockets on loopback (mns_ros.ros.dds)
    t_start = time.monotonic()
    rd = opt.run
    mind = rd.mind()
    grasps = plan(rd, opt.instances, opt.own)
    out = DemoOutcome(log_dir=opt.log_dir or default_log_dir("mns_demo"))
    where = f" in namespace /{opt.namespace}" if opt.namespace else ""
    logs = "attached to a running graph" if opt.attach else f"node logs in {out.log_dir}"
    say(
        f"mns demo: run {rd.path} ({rd.manifest().get('profile', '?')} profile, dataset "
        f"{rd.dataset().meta.get('source', '?')}); ROS_DOMAIN_ID "
        f"{os.environ.get('ROS_DOMAIN_ID', '0')}{where}; {logs}"
    )
    session = graph_session(rd, opt.attach, opt.namespace, opt.rate, out.log_dir)
    try:
        with session as (client, graph):
            try:
                _perform(opt, client, graph, rd, mind, grasps, out, say, t_start)
            except Exception:
                if client.node.context.ok():
                    raise
                # Ctrl-C or SIGTERM shut rclpy down under a call in flight (which then fails
                # as whatever it was doing, e.g. a pybind11 conversion): an interruption
                raise KeyboardInterrupt from None
            finally:
                if out.recording is not None:  # before the nodes go: their shutdown is not
                    out.recorded = _finish_recording(out.recording, out.failures)  # the demo
    except KeyboardInterrupt:
        out.interrupted = True
    out.seconds = time.monotonic() - t_start
    if out.rows and not out.interrupted:
        out.picture = opt.figure or os.path.join(out.log_dir, "mirror_codes.png")
        try:
            os.makedirs(os.path.dirname(os.path.abspath(out.picture)), exist_ok=True)
            figure(out.rows, out.picture)
        except OSError as exc:
            say(f"\n(no picture: {exc})")
            out.picture = None
    return out


def _perform(opt, client, graph, rd, mind, grasps, out, say, t_start) -> None:
    """The demo's grasps, then (``opt.imitate``) its imitation section."""
    nodes = "the running graph" if graph is None else f"{len(graph.children)} nodes"
    say(
        f"graph up after {time.monotonic() - t_start:.1f} s: {nodes}; {len(grasps)} "
        f"grasps" + ("" if opt.attach else f" at {opt.rate:g}x real time")
    )
    if opt.record:
        out.recording = _start_recording(opt, client, rd, say)
    live = Live(client, mind, sys.stdout.isatty())
    client.on_message = live.on_message
    section = None
    for g in grasps:
        if section != g.actor:
            section = g.actor
            say(
                "\nthe robot grasps by itself (F5 from its own movement, STSp from its own view):"
                if g.actor == 0
                else "\nthe demonstrator grasps; the robot only watches (held-out instances):"
            )
        row, failure = one_grasp(client, live, g, opt.timeout, say)
        if row is not None:
            out.rows.append(row)
            say(_head(g) + _line(row))
        if failure is not None:
            out.failures.append(failure)
        dead = graph.dead() if graph is not None else []
        if dead:
            out.failures.append(f"node {dead[0].spec.name} exited (log: {dead[0].log_path})")
            break
    if client.first_mirror_wall is not None:
        out.first_mirror_s = client.first_mirror_wall - t_start
    if opt.imitate:
        say(
            "\nthe robot imitates what it sees (grasp type from its mirror code, then its own "
            "grasp):"
        )
        out.imitation = imitation_summary(
            imitate(client, rd, opt.imitate, timeout=opt.timeout, say=say)
        )


def _start_recording(opt: DemoOptions, client: MnsClient, rd: RunDir, say) -> BackgroundRecording:
    """Record RECORD_TOPICS into ``opt.record`` from now on, once every topic is recorded
    from each of its publishers and the nodes have matched the recorder (DemoError if that
    does not happen in 30 s)."""

    def log(line: str) -> None:  # the per-topic lines would drown the demo
        if line.startswith(("warning", "not recording")):
            say(f"mns demo: recorder: {line}")

    topics = [client.topic(t) for t in RECORD_TOPICS]
    recording = BackgroundRecording(
        opt.record,
        topics,
        log=log,
        storage=opt.storage,
        custom_data={"mns_ros.recorded_by": "mns demo", "mns_ros.run_dir": str(rd.path)},
    ).start()
    if not recording.wait_ready(30.0):
        if recording.running:
            missing = [t for t in topics if client.node.count_publishers(t) == 0]
            recording.finish()
            more = f" (no publisher of {', '.join(missing)})" if missing else ""
            raise DemoError(
                f"--record: the recorder was not receiving every topic after 30 s{more}"
            )
        try:
            recording.finish()
        except (ValueError, RuntimeError) as exc:
            raise DemoError(f"--record {opt.record}: {exc}") from None
    missing = client.wait_matched([s.name for s in GRAPH], 30, also_reading=RECORD_TOPICS)
    if missing:  # the recorder hears the nodes; now they must know of it
        recording.finish()
        raise DemoError(
            f"--record: the graph's nodes did not match the recorder within 30 s: "
            f"{', '.join(missing)}"
        )
    say(f"recording {len(topics)} topics to {opt.record} ({opt.storage})")
    return recording


def _finish_recording(recording: BackgroundRecording, failures: list[str]) -> dict | None:
    """Finish the bag; what it holds (path, messages, per-topic counts, messages lost on the
    way to the recorder, a line to print). A loss is shown, not a failure: the graph ran."""
    try:
        s = recording.finish()
    except (ValueError, RuntimeError) as exc:
        failures.append(f"the recording {recording.path} failed: {exc}")
        return None
    empty = [t for t in recording.topics if not s.counts.get(t)]
    line = (
        f"recorded {s.message_count} messages on {len(s.counts)} topics to {s.path} "
        f"(finished; `mns bag info {s.path}`)"
        + (f"; nothing on {', '.join(empty)}" if empty else "")
        + s.lost_line()
    )
    return {
        "path": str(s.path),
        "messages": s.message_count,
        "topics": dict(s.counts),
        "lost": dict(s.lost),
        "line": line,
    }
