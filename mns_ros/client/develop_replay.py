"""A development replayed: the bag of an ``mns develop`` run played into fresh learning
nodes (camera, f5, stsp, bal_pf, stsa; no simulator, no motor) started as the
development started them (its develop.json keeps their parameters: the seeds of the
untrained weights, the schedule). The nodes learn from each own grasp as it completes,
in the order of the sequences' stamps, so the models they write equal the development's
bit for bit - what this module checks, file by file.
"""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..bags.grasps import grasps
from ..bags.player import Player
from ..bags.reader import BagError, open_bag
from ..graph import node
from ..paths import default_params_file
from ..pipeline.rundir import RunDir, RunDirError
from ..ros.launcher import GraphProcesses, GraphStartError, default_log_dir, start_and_wait
from .client import ClientError, MnsClient
from .demo import DemoError
from .develop import LEARNING_NODES, learnt_grasps

__all__ = ["MODEL_FILES", "REPLAYED_TOPICS", "replay_development", "same_model"]

REPLAY_NODES = ("camera", *LEARNING_NODES)
# the inputs of the camera and the learning nodes; their outputs they make again
REPLAYED_TOPICS = ("/arm/keypoints", "/joint_states", "/mns/grasp_event", "/clock")
MODEL_FILES = ("f5_msom.npz", "stsp_msom.npz", "pf_bal.npz", "stsa_som.npz", "readout.npz")
_META = "__meta_json__"  # learned-from counts differ in nothing that matters; arrays do


def same_model(a: Path, b: Path) -> bool:
    """Two model files hold the same arrays, bit for bit (their metadata aside)."""
    with np.load(a, allow_pickle=False) as x, np.load(b, allow_pickle=False) as y:
        keys = set(x.files) - {_META}
        if keys != set(y.files) - {_META}:
            return False
        return all(
            x[k].dtype == y[k].dtype
            and x[k].shape == y[k].shape
            and x[k].tobytes() == y[k].tobytes()
            for k in keys
        )


def _development(dev: Path) -> dict:
    try:
        doc = json.loads((dev / "develop.json").read_text())
        missing = [k for k in ("learning", "bag", "base_run") if k not in doc]
        if missing:
            raise KeyError(", ".join(missing))
    except FileNotFoundError:
        raise DemoError(f"{dev}: not a development run (no develop.json)") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DemoError(f"{dev}/develop.json: unreadable ({exc})") from None
    return doc


def replay_development(
    dev: Path,
    out: Path,
    rate: float = 2.0,
    log_dir: str | None = None,
    say: Callable[[str], None] = print,
) -> dict:
    """Replay the development run ``dev`` into learning nodes writing into ``out``; the
    summary: own grasps replayed, per model file whether it equals the development's,
    messages lost on the way (DemoError when it cannot run)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    doc = _development(dev)
    try:
        bag = open_bag(doc["bag"])
        base = RunDir(doc["base_run"]).validate()
    except (BagError, RunDirError) as exc:
        raise DemoError(str(exc)) from None
    own = sum(1 for g in grasps(bag) if g.complete and g.actor == "self")
    out.mkdir(parents=True, exist_ok=True)
    params = {n: dict(p, checkpoint_dir=str(out)) for n, p in doc["learning"].items()}
    log_dir = log_dir or default_log_dir("mns_develop_replay")
    graph = GraphProcesses(
        [node(n) for n in REPLAY_NODES],
        log_dir,
        default_params_file(),
        params,
        run_dir=str(base.path),
    )
    say(f"replaying {bag.path} ({own} own grasps) into {', '.join(REPLAY_NODES)}; logs {log_dir}")
    stop = threading.Event()
    played: dict = {}
    try:
        with MnsClient(joint_names=base.encoding().joint_names) as client:
            # the bag's publishers are the client's: the nodes count as matched once they
            # have matched them, and nothing played before is lost
            try:
                player = Player(client.node, bag, REPLAYED_TOPICS, rate)
                start_and_wait(graph, client.node, 90.0)
                client.wait_ready(60, nodes=REPLAY_NODES)
            except BagError as exc:
                raise DemoError(str(exc)) from None
            except (GraphStartError, ClientError) as exc:
                raise DemoError(str(exc)) from None

            def playback() -> None:
                try:
                    played["stats"] = player.play(stop.is_set)
                    player.wait_for_acks(5.0)
                except Exception as exc:  # reported below, in the caller's thread
                    played["error"] = exc

            thread = threading.Thread(target=playback, daemon=True)
            thread.start()
            expected = bag.duration_ns / 1e9 / rate + 120.0
            if not client.poll(lambda: not thread.is_alive(), expected):
                raise DemoError(f"the playback did not end within {expected:.0f} s")
            if "error" in played:
                raise DemoError(f"playback failed: {played['error']}")
            if not client.poll(lambda: min(learnt_grasps(client).values()) >= own, 60.0):
                counts = learnt_grasps(client)
                raise DemoError(f"the nodes did not learn all {own} own grasps: {counts}")
            lost = client.lost(REPLAY_NODES)
    finally:
        stop.set()
        graph.stop()  # the learning nodes write their models on the way out
    identical = {
        f: (dev / f).is_file() and (out / f).is_file() and same_model(dev / f, out / f)
        for f in MODEL_FILES
    }
    return {"own_grasps": own, "identical": identical, "lost": lost, "out": str(out)}
