"""``mns develop`` as a library: the mirror system develops live in the graph.

The graph comes up with its learning nodes (f5, stsp, bal_pf, stsa with ``learning``) on
untrained maps, the shipped executive policy moving the arm, the simulator free-running.
The robot performs N own grasps on random placements; the nodes learn from each as it
completes (mns_ros.pipeline.development: maps first, then BAL phase 1 and 2, then STSa)
and write their models into the run directory every M grasps and at the end. Every M
grasps learning pauses (probes are the demonstrator's grasps, which no node learns from)
while the demonstrator performs probe grasps at placements never used for learning, from
the four trained perspectives (and, in the last round, the intermediate angles): the
recognition from the mirror code is the learning curve. Progress goes out on
``mns/development`` (``ros2 topic echo /mns/development``).

At the end the run directory is a run like any other (``mns evaluate``, ``mns up --run``),
and beside it the same grasps, taken from the development's bag as ``mns train
--from-bag`` takes them, train a run offline (``<out>/offline``), evaluated on the same
probes: how close learning as it happens comes to learning offline.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mns_msgs.msg import Development
from tqdm import tqdm

from .. import __version__
from ..bags.dataset import source_from_bags
from ..bags.recorder import BackgroundRecording
from ..body import GRASPS, PERSPECTIVES
from ..files import atomic_write_json, file_sha256
from ..graph import GRAPH, topics_of
from ..models.io import save_npz
from ..paths import default_params_file
from ..pipeline import profiles
from ..pipeline.evaluate import Codes, assoc_stats, evaluate_mind, mirror_measures
from ..pipeline.rundir import CURVES_KIND, CURVES_VERSION, FILES, FORMAT_VERSION, RunDir
from ..pipeline.train import train_run
from ..ros.launcher import GraphProcesses, GraphStartError, default_log_dir, start_and_wait
from .client import ClientError, MnsClient
from .demo import DemoError
from .plan import plan

__all__ = [
    "INTERMEDIATE",
    "LEARNING_NODES",
    "DevelopOptions",
    "develop",
    "heldout_recognition",
    "learning_params",
    "learnt_grasps",
]

INTERMEDIATE = (45, 135, 225, 315)
LEARNING_NODES = ("f5", "stsp", "bal_pf", "stsa")


@dataclass
class DevelopOptions:
    base: RunDir  # the run whose shapes, encoding and executive policy the development uses
    out: Path
    grasps: int = 300
    probe_every: int = 50
    probe_instances: int = 1  # held-out instances per grasp type in a probe round
    record: str | None = None  # the bag (default: <out>/bag)
    seed: int = 0
    offline: bool = True
    log_dir: str | None = None
    timeout: float = 60.0


@dataclass
class Probe:
    grasps: int  # own grasps experienced when it ran
    recognition: dict[str, float] = field(default_factory=dict)  # perspective -> share right
    trials: dict[str, int] = field(default_factory=dict)
    sequences: list = field(default_factory=list)  # (perspective, grasp, visual (T, 40))


def learning_params(opt: DevelopOptions) -> dict[str, dict]:
    """The learning nodes' parameters (develop.json keeps them: a replay of the bag into
    nodes started with them learns the same weights)."""
    learn = {
        "learning": True,
        "from_scratch": True,
        "develop_grasps": opt.grasps,
        "checkpoint_every": opt.probe_every,
    }
    return {n: dict(learn, seed=opt.seed + i) for i, n in enumerate(LEARNING_NODES)}


def _overrides(opt: DevelopOptions) -> dict[str, dict]:
    out = {n: dict(p, checkpoint_dir=str(opt.out)) for n, p in learning_params(opt).items()}
    out["arm_sim"] = {"real_time_factor": 0.0}  # in lockstep: as fast as the motor goes
    out["cacla_motor"] = {"home_steps": 6, "hold": 0.0, "seed": opt.seed}
    return out


def develop(opt: DevelopOptions, say: Callable[[str], None] = print) -> dict:
    """Run the development (see the module docstring); its summary (the JSON of
    ``mns develop --json``). DemoError when the graph cannot run it."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    t0 = time.monotonic()
    opt.out.mkdir(parents=True, exist_ok=True)
    bag = opt.record or str(opt.out / "bag")
    log_dir = opt.log_dir or default_log_dir("mns_develop")
    probes = plan(opt.base, opt.probe_instances, own=0)  # held-out placements, 4 views each
    mind = opt.base.mind()
    graph = GraphProcesses(
        GRAPH, log_dir, default_params_file(), _overrides(opt), run_dir=str(opt.base.path)
    )
    curve: list[Probe] = []
    recording = None
    own: list[int] = []
    say(
        f"mns develop: {opt.grasps} own grasps, probes every {opt.probe_every}; models into "
        f"{opt.out}; node logs in {log_dir}"
    )
    try:
        with MnsClient(joint_names=mind.encoding.joint_names) as client:
            try:
                start_and_wait(graph, client.node, 90.0)
                client.wait_ready(60)
            except (GraphStartError, ClientError) as exc:
                raise DemoError(str(exc)) from None
            progress = client.node.create_publisher(
                Development, client.topic("mns/development"), 10
            )
            recording = BackgroundRecording(
                bag,
                [client.topic(t.name) for t in topics_of(record_only=True)],
                log=lambda line: None,
                custom_data={"mns_ros.recorded_by": "mns develop"},
            ).start()
            if not recording.wait_ready(30.0):
                raise DemoError("the recorder did not hear every topic within 30 s")
            missing = client.wait_matched(
                [s.name for s in GRAPH],
                30,
                also_reading=[t.name for t in topics_of(record_only=True)],
            )
            if missing:
                raise DemoError(f"the nodes did not match the recorder: {', '.join(missing[:4])}")
            bar = _bar(opt.grasps)
            for i in range(opt.grasps):
                if i % opt.probe_every == 0 and i > 0:
                    _wait_learned(client, len(own), say)  # probes see the models as of now
                    curve.append(_probe_round(client, probes, i, say, opt))
                r = client.grasp(
                    GRASPS[i % len(GRASPS)],
                    "robot",
                    timeout=opt.timeout,
                    need=("f5", "stsp", "mirror"),
                    recognitions=(),
                )
                if r.ok:
                    own.append(r.seq)
                state = _state(client, i + 1, opt, t0, curve)
                progress.publish(_development_msg(state))
                _show(bar, state, say)
            learned = _wait_learned(client, len(own), say)
            lost = client.lost()
            learn_ms = {
                n: float(v or "nan")
                for n, v in client.value("time/learn_ms_max", LEARNING_NODES).items()
            }
            say(
                "longest learning step: "
                + ", ".join(f"{k} {v:.0f} ms" for k, v in learn_ms.items())
                + f"; messages lost on the way: {lost or 'none'}"
            )
            curve.append(_probe_round(client, probes, opt.grasps, say, opt, intermediate=True))
            if bar is not None:
                bar.close()
    except KeyboardInterrupt:
        say("mns develop: interrupted; the models learned so far are in the run directory")
        raise
    finally:
        if recording is not None:
            recording.finish()
        graph.stop()  # the learning nodes write their models on the way out
    seconds = time.monotonic() - t0
    say(f"development done in {seconds:.0f} s: {len(own)} own grasps; assembling the run")
    rd, dataset = _assemble(opt, bag, curve, seconds)
    result = {
        "grasps": opt.grasps,
        "own_grasps_complete": len(own),
        "learned": learned,
        "learn_ms_max": learn_ms,  # the longest learning step of each node
        "lost": lost,
        "seconds": round(seconds, 1),
        "curve": [{"grasps": p.grasps, "recognition": p.recognition} for p in curve],
        "final": curve[-1].recognition if curve else {},
        "run": str(rd.path),
        "bag": os.path.abspath(bag),
        "base_run": str(opt.base.path),
        "learning": learning_params(opt),
    }
    # the same evaluation at a finer grain than the probes: every held-out instance of the
    # base run's dataset, every trained view, offline through each run's models
    result["heldout"] = {"live": heldout_recognition(opt.base, rd.mind())}
    if opt.offline:
        say("the same grasps offline (mns train --from-bag, the quick profile) ...")
        result["offline"], offline_mind = _offline(opt, dataset, curve[-1], say)
        result["heldout"]["offline"] = heldout_recognition(opt.base, offline_mind)
    for name, rec in result["heldout"].items():
        shown = "  ".join(f"{v}: {r:.2f}" for v, r in rec.items())
        say(f"{name}, the base run's held-out instances ({opt.base.path.name}): {shown}")
    atomic_write_json(opt.out / "develop.json", result)
    _figure(result, opt.out / "learning_curve.png")
    return result


# --- probes ----------------------------------------------------------------------------------
def _probe_round(client: MnsClient, probes, grasps: int, say, opt, intermediate=False) -> Probe:
    """The demonstrator's held-out grasps from every trained perspective (and the
    intermediate angles in the last round); the share recognised from the mirror code."""
    views = PERSPECTIVES + (INTERMEDIATE if intermediate else ())
    right: dict[int, int] = {v: 0 for v in views}
    trials: dict[int, int] = {v: 0 for v in views}
    probe = Probe(grasps)
    instances = {g.label: (g.grasp, g.placement, g.start) for g in probes}  # all views each
    for grasp, placement, start in instances.values():
        for v in views:
            r = client.grasp(
                grasp,
                "demonstrator",
                v,
                placement=placement,
                start=start,
                timeout=opt.timeout,
                need=("mirror",),
                recognitions=("mirror",),
            )
            trials[v] += 1
            if r.ok and r.recognized.get("mirror") == GRASPS[grasp]:
                right[v] += 1
            if r.sequence is not None and r.sequence.end is not None:
                probe.sequences.append((v, grasp, r.sequence.visual()))
    probe.recognition = {str(v): right[v] / trials[v] for v in views if trials[v]}
    probe.trials = {str(v): trials[v] for v in views}
    shown = "  ".join(f"{v}: {probe.recognition[str(v)]:.2f}" for v in views)
    say(f"probe after {grasps} own grasps - recognised from the mirror code: {shown}")
    return probe


# --- progress --------------------------------------------------------------------------------
def learnt_grasps(client: MnsClient) -> dict[str, int]:
    """Own grasps each learning node has learnt, per its /diagnostics (-1: not heard)."""
    return {n: int(v or -1) for n, v in client.value("learn/grasps", LEARNING_NODES).items()}


def _wait_learned(client: MnsClient, n: int, say, timeout: float = 60.0) -> dict[str, int]:
    """Wait until every learning node has learnt the ``n`` complete own grasps (learning
    trails the grasps by its compute time); say which did not, and how many they learnt."""
    client.poll(lambda: min(learnt_grasps(client).values()) >= n, timeout)
    learned = learnt_grasps(client)
    short = [f"{k} {v}" for k, v in learned.items() if v < n]
    if short:
        say(f"mns develop: not every node learnt all {n} own grasps: {', '.join(short)}")
    return learned


def _state(client: MnsClient, done: int, opt: DevelopOptions, t0: float, curve) -> dict:
    d = {n: client.diagnostics.get(n, {}) for n in client.node_names(LEARNING_NODES)}
    f5, stsp, bal = (d[n] for n in client.node_names(("f5", "stsp", "bal_pf")))
    return {
        "grasps": done,
        "planned": opt.grasps,
        "seconds": time.monotonic() - t0,
        "f5_qe": float(f5.get("learn/qe", "nan")),
        "stsp_qe": float(stsp.get("learn/qe", "nan")),
        "bal_pat_succ_B": float(bal.get("learn/pat_succ_B", "nan")),
        "probe": curve[-1].recognition if curve else {},
    }


def _show(bar, state: dict, say) -> None:
    probe = " ".join(f"{k}:{v:.2f}" for k, v in state["probe"].items()) or "-"
    text = (
        f"F5 QE {state['f5_qe']:.3f} STSp QE {state['stsp_qe']:.3f} "
        f"BAL patSucc B {state['bal_pat_succ_B']:.2f} probe {probe}"
    )
    if bar is not None:
        bar.update(1)
        bar.set_postfix_str(text)
    elif state["grasps"] % 25 == 0:
        say(f"{state['grasps']}/{state['planned']} own grasps, {state['seconds']:.0f} s: {text}")


def _bar(total: int):
    if not sys.stderr.isatty():
        return None
    return tqdm(total=total, desc="own grasps", unit="grasp", dynamic_ncols=True)


def _development_msg(state: dict) -> Development:
    msg = Development(
        grasps=state["grasps"],
        grasps_planned=state["planned"],
        seconds=state["seconds"],
        f5_qe=state["f5_qe"],
        stsp_qe=state["stsp_qe"],
        bal_pat_succ_b=state["bal_pat_succ_B"],
    )
    msg.perspectives = [int(k) for k in state["probe"]]
    msg.recognition = [float(v) for v in state["probe"].values()]
    return msg


# --- the run directory -------------------------------------------------------------------
def _assemble(opt: DevelopOptions, bag: str, curve: list[Probe], seconds: float):
    """Make the directory a run: what the nodes wrote (the models) plus the base run's
    encoding and executive policy, the dataset of the own grasps (from the bag, as
    ``mns train --from-bag`` reads it), the learning curve, the metrics and run.json."""
    out, base = opt.out, opt.base
    shutil.copyfile(base.file("encoding.json"), out / "encoding.json")
    policy = base.file("executive.npz")
    if policy.is_file():
        shutil.copyfile(policy, out / "executive.npz")
    dataset, source = source_from_bags([bag], str(base.path))
    dataset.save(str(out / "dataset.npz"))
    rows = np.arange(len(dataset))
    curves = {"probe_grasps": np.array([p.grasps for p in curve], dtype=np.int64)}
    for v in sorted({k for p in curve for k in p.recognition}, key=int):
        curves[f"probe_{v}"] = np.array([p.recognition.get(v, np.nan) for p in curve])
    save_npz(out / "curves.npz", CURVES_KIND, CURVES_VERSION, curves, {"kind": "development"})
    manifest = {
        "format_version": FORMAT_VERSION,
        "mns_ros_version": __version__,
        "status": "training",
        "profile": "development",
        "seed": opt.seed,
        "command": " ".join(sys.argv),
        "dataset": dict(source, instances=len(dataset)),
        "base_run": str(base.path),
        "grasps": opt.grasps,
        "probe_every": opt.probe_every,
        "seconds": round(seconds, 1),
        "split": {
            "train": rows.tolist(),
            "test": [],
            "rule": "every own grasp of the development trained the models, as it came",
        },
    }
    atomic_write_json(out / "run.json", manifest)
    rd = RunDir(out)
    mind = rd.mind()
    metrics = {
        "run": {
            "profile": "development",
            "seed": opt.seed,
            "instances": len(dataset),
            "train": len(dataset),
            "heldout": 0,
        }
    }
    codes = Codes(mind, dataset)
    metrics.update(evaluate_mind(mind, dataset, rows, np.array([], dtype=np.int64), codes))
    X = codes.motor_bits(rows)
    pf = mind.pf
    one = {
        "phase1": assoc_stats(pf.evaluate(X, codes.stsp_bits(rows, 0))),
        "phase2": assoc_stats(
            pf.evaluate(np.repeat(X, len(PERSPECTIVES), axis=0), codes.stsp_bits(rows))
        ),
    }
    metrics["bal"] = {
        "nets": 1,
        "live_net": 0,
        "selection": "the one net the development learned",
        "lam": pf.lam,
        "n_h": pf.n_h,
        "prune": "none",
        "train_instances": {"phase1": len(rows), "phase2": len(rows)},
        **one,
        "live": metrics["bal"]["live"],
    }
    metrics["development"] = {
        "curve": [{"grasps": p.grasps, "recognition": p.recognition} for p in curve]
    }
    atomic_write_json(out / "metrics.json", metrics)
    manifest["status"] = "complete"
    manifest["files"] = {
        n: file_sha256(out / n) for n in FILES if n != "run.json" and (out / n).exists()
    }
    atomic_write_json(out / "run.json", manifest)
    return rd.validate(), dataset


def _offline(opt: DevelopOptions, dataset, probe: Probe, say) -> dict:
    """``mns train --from-bag`` on the development's own grasps (every one trains: no
    held-out share), recognising the last probe round's sequences."""
    every = ["split.test_fraction=0.0", "split.successful_only=false"]  # as learned live
    params = profiles.override(profiles.get("quick"), every)
    rd = train_run(
        dataset,
        opt.out / "offline",
        params,
        opt.seed,
        command="mns develop (offline)",
        source={"kind": "bags", "path": str(opt.out / "bag")},
        profile="quick",
        force=True,
        progress=False,
        report=False,
    )
    mind = rd.mind()
    right: dict[str, list[bool]] = {}
    for v, grasp, visual in probe.sequences:
        if len(visual):
            right.setdefault(str(v), []).append(mind.observe(visual).grasp_mirror == grasp)
    out = {v: float(np.mean(r)) for v, r in sorted(right.items(), key=lambda kv: int(kv[0]))}
    say("offline on the same grasps: " + "  ".join(f"{v}: {r:.2f}" for v, r in out.items()))
    return out, mind


def heldout_recognition(base: RunDir, mind) -> dict[str, float]:
    """Recognition from the mirror code of every held-out instance of ``base``'s dataset
    at each trained perspective, by ``mind`` (a developed run's or its offline twin's):
    ``mns evaluate``'s held-out measure, on another run's models."""
    _, test = base.split()
    m = mirror_measures(Codes(mind, base.dataset()), test)
    return {str(d): m[str(d)]["recognition"] for d in PERSPECTIVES}


def _figure(result: dict, path: Path) -> None:
    import matplotlib  # noqa: PLC0415 - pictures only at the end

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    curve = result["curve"]
    offline = result.get("offline") or {}
    styles = zip(PERSPECTIVES, ("-", "--", "-.", ":"), ("o", "s", "^", "D"), (9, 7, 5, 4))
    for v, ls, marker, ms in styles:  # lines often coincide: each its own dash and marker
        xs = [p["grasps"] for p in curve if str(v) in p["recognition"]]
        ys = [p["recognition"][str(v)] for p in curve if str(v) in p["recognition"]]
        (line,) = ax.plot(xs, ys, ls=ls, marker=marker, ms=ms, label=f"{v} deg")
        if str(v) in offline:  # the offline run on the same grasps, at the end
            ax.plot([result["grasps"]], [offline[str(v)]], "x", ms=9, color=line.get_color())
    ax.axhline(1 / 3, ls="--", lw=0.8, color="k", label="chance")
    ax.set_xlabel("own grasps experienced")
    ax.set_ylabel("probe recognition from the mirror code")
    ax.set_ylim(0, 1.05)
    title = "the mirror system developing live"
    ax.set_title(title + (" (x: offline on the same grasps)" if offline else ""), fontsize=9)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
