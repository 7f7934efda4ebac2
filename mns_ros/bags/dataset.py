"""A :class:`~mns_ros.data.dataset.GraspDataset` from bags of the robot's own grasps
(for ``mns train --from-bag``).

Per complete grasp (START..END of one sequence_id, :mod:`mns_ros.bags.grasps`):
- labels: grasp type and success from the grasp events;
- visual rows: the ``retina`` of the ``mns_msgs/Keypoints`` on the visual topic
  (``/stsp/input``) of that sequence_id, one row per ``step`` 0..T-1, for each of the four
  perspectives; T is the END event's ``steps`` (or, if 0, the steps seen);
- motor rows: for each step, the ``sensor_msgs/JointState`` in force at the step's time,
  i.e. the last one whose header stamp is not later than the step's Keypoints header stamp
  (both carry simulation time), its positions in ``joint_names`` order, mapped linearly
  from ``joint_range`` to [-1, 1] and clipped (``to_unit``), as the live F5 node maps them.
A grasp whose visual steps or perspectives are incomplete raises ValueError naming it."""

from __future__ import annotations

import hashlib
import os
import shutil
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..body import GRASPS, N_JOINTS, N_RETINA, PERSPECTIVES
from ..data.dataset import GraspDataset, to_unit
from ..files import dir_sha256
from ..pipeline.rundir import RunDir, RunDirError
from ..pipeline.sources import SourceError
from ..ros.stamps import stamp_ns
from .grasps import GRASP_EVENT_TOPIC, GraspSequence, grasp_sequences
from .reader import Bag, BagError, open_bag, read_messages

JOINT_TOPIC = "/joint_states"
VISUAL_TOPIC = "/stsp/input"


class JointTrack:
    """All joint states of a bag as arrays: header stamps (n,) and positions (n, joints)."""

    def __init__(self, bag: Bag, joint_names: Sequence[str], topic: str = JOINT_TOPIC):
        stamps, rows = [], []
        index: dict[tuple, list[int]] = {}
        for m in read_messages(bag, [topic]):
            names = tuple(m.message.name)
            cols = index.get(names)
            if cols is None:
                missing = [j for j in joint_names if j not in names]
                if missing:
                    raise ValueError(
                        f"bag '{bag.path}': a {topic} message at {m.timestamp} ns lacks "
                        f"joint(s) {', '.join(missing)}"
                    )
                cols = index[names] = [names.index(j) for j in joint_names]
            stamps.append(stamp_ns(m.message.header.stamp))
            rows.append(np.asarray(m.message.position, dtype=np.float64)[cols])
        if not stamps:
            raise ValueError(f"bag '{bag.path}' holds no joint states on {topic}")
        order = np.argsort(np.asarray(stamps), kind="stable")
        self.stamps = np.asarray(stamps, dtype=np.int64)[order]
        self.positions = np.asarray(rows)[order]
        if not self.stamps.any():
            raise ValueError(
                f"bag '{bag.path}': the header stamps of {topic} are all zero; "
                "motor rows are matched to steps by stamp"
            )

    def at(self, stamps_ns: np.ndarray) -> np.ndarray:
        """Positions in force at each stamp (the last state stamped at or before it)."""
        idx = np.searchsorted(self.stamps, stamps_ns, side="right") - 1
        if (idx < 0).any():
            first = int(stamps_ns[idx < 0][0])
            raise ValueError(f"no joint state stamped at or before {first} ns")
        return self.positions[idx]


def visual_rows(seq: GraspSequence, topic: str = VISUAL_TOPIC) -> tuple[np.ndarray, np.ndarray]:
    """(visual (4, T, 40) in PERSPECTIVES order, stamps (T,) ns of the steps) of one grasp."""
    g = seq.grasp
    by_view: dict[int, dict[int, tuple[int, list]]] = {p: {} for p in PERSPECTIVES}
    for m in seq.messages.get(topic, []):
        kp = m.message
        p = int(kp.perspective)
        if p not in by_view:
            raise ValueError(
                f"grasp {g.sequence_id}: a Keypoints message with perspective {p} "
                f"(expected one of {PERSPECTIVES})"
            )
        if len(kp.retina) != N_RETINA:
            raise ValueError(
                f"grasp {g.sequence_id}: Keypoints step {kp.step} at {p} deg has "
                f"{len(kp.retina)} retina values, expected {N_RETINA}"
            )
        by_view[p][int(kp.step)] = (stamp_ns(kp.header.stamp), list(kp.retina))
    seen = max((max(v) + 1 for v in by_view.values() if v), default=0)
    steps = g.steps or seen
    if steps < 1:
        raise ValueError(f"grasp {g.sequence_id}: no visual steps on {topic}")
    for p, rows in by_view.items():
        missing = sorted(set(range(steps)) - set(rows))
        if missing:
            shown = ", ".join(map(str, missing[:8])) + (" ..." if len(missing) > 8 else "")
            raise ValueError(
                f"grasp {g.sequence_id} ({g.grasp}): {topic} lacks step(s) {shown} "
                f"of {steps} at perspective {p} deg"
            )
    visual = np.array(
        [[by_view[p][s][1] for s in range(steps)] for p in PERSPECTIVES], dtype=np.float32
    )
    stamps = np.array([by_view[PERSPECTIVES[0]][s][0] for s in range(steps)], dtype=np.int64)
    return visual, stamps


def dataset_from_bags(
    bags: Iterable[str | Path | Bag],
    joint_names: Sequence[str],
    joint_range: np.ndarray,
    retina_range: np.ndarray,
    actor: str = "self",
    joint_topic: str = JOINT_TOPIC,
    visual_topic: str = VISUAL_TOPIC,
    event_topic: str = GRASP_EVENT_TOPIC,
) -> GraspDataset:
    """The dataset of every complete grasp by ``actor`` ('self', 'other' or 'any') in the
    bags. Incomplete grasps (cut by the recording) are skipped and listed in ``meta``.
    BagError for an unreadable bag or one without grasp events; ValueError for data that
    does not make a dataset."""
    joint_range = np.asarray(joint_range, dtype=np.float64)
    if len(joint_names) != N_JOINTS or joint_range.shape != (N_JOINTS, 2):
        raise ValueError(f"need {N_JOINTS} joint names and a ({N_JOINTS}, 2) joint_range")
    if not (joint_range[:, 1] > joint_range[:, 0]).all():
        raise ValueError("joint_range: every upper limit must exceed its lower limit")
    if actor not in ("self", "other", "any"):
        raise ValueError(f"actor must be 'self', 'other' or 'any', got '{actor}'")
    grasp, instance, success, motor, visual = [], [], [], [], []
    counts = [0] * len(GRASPS)
    sources, skipped, origin = [], [], []
    for item in bags:
        bag = item if isinstance(item, Bag) else open_bag(item)
        sources.append(str(bag.path))
        track = JointTrack(bag, joint_names, joint_topic)
        for seq in grasp_sequences(bag, [visual_topic], event_topic=event_topic):
            g = seq.grasp
            if actor != "any" and g.actor != actor:
                continue
            if not g.complete or g.grasp_index < 0:
                skipped.append(
                    {
                        "bag": str(bag.path),
                        "sequence_id": g.sequence_id,
                        "why": "incomplete" if not g.complete else f"grasp type {g.grasp}",
                    }
                )
                continue
            v, stamps = visual_rows(seq, visual_topic)
            try:
                m = to_unit(track.at(stamps), joint_range)
            except ValueError as exc:
                raise ValueError(f"bag '{bag.path}', grasp {g.sequence_id}: {exc}") from None
            origin.append({"bag": str(bag.path), "sequence_id": g.sequence_id})
            grasp.append(g.grasp_index)
            instance.append(counts[g.grasp_index])
            counts[g.grasp_index] += 1
            success.append(bool(g.success))
            motor.append(m)
            visual.append(v)
    if not grasp:
        raise BagError(
            f"no complete grasps by actor '{actor}' in {', '.join(sources) or 'no bags'}"
            + (f" ({len(skipped)} skipped)" if skipped else "")
        )
    meta = {
        "source": "bags",
        "bags": sources,
        "actor": actor,
        "joint_topic": joint_topic,
        "visual_topic": visual_topic,
        "event_topic": event_topic,
        "skipped": skipped,
        "rows": origin,
    }
    return GraspDataset(
        grasp,
        instance,
        success,
        motor,
        visual,
        tuple(joint_names),
        joint_range,
        np.asarray(retina_range, dtype=np.float64),
        meta,
    )


def source_from_bags(bags: list[str], encoding_run: str) -> tuple[GraspDataset, dict[str, Any]]:
    """The robot's own complete grasps in rosbag2 bags (mns_ros.bags.dataset_from_bags);
    joint states are rescaled with the encoding of the run the graph ran on when recording
    (the retina values in the bag already are)."""

    rd = RunDir(encoding_run)
    try:
        enc = rd.encoding()
    except RunDirError as exc:
        raise SourceError(f"--encoding {exc}") from None
    for b in bags:
        if not Path(b).exists():
            raise SourceError(f"--from-bag {b}: no such bag")
    try:
        ds = dataset_from_bags(
            bags, enc.joint_names, enc.joint_range, enc.retina_range, actor="self"
        )
    except (BagError, ValueError) as exc:
        raise SourceError(f"--from-bag: {exc}") from None
    # The retina values in the bag come from the eye of the recording run's camera node
    # (its dataset's): a run trained on them must look through the same eye.
    if rd.file("dataset.npz").is_file():
        try:
            recorded_with = rd.dataset().meta
        except RunDirError as exc:
            raise SourceError(f"--encoding {exc}") from None
        for key in ("camera", "workspace_axis", "control_dt"):
            if key in recorded_with:
                ds.meta[key] = recorded_with[key]
    policy = recording_policy(Path(encoding_run))
    h = hashlib.sha256()
    for b in bags:
        p = Path(b)
        h.update(dir_sha256(p).encode() if p.is_dir() else p.read_bytes())
    return ds, {
        "kind": "bags",
        "path": [os.path.abspath(b) for b in bags],
        "sha256": h.hexdigest(),
        "encoding_from": os.path.abspath(encoding_run),
        "skipped": ds.meta.get("skipped", []),
        "executive_policy": None if policy is None else str(policy.resolve()),
    }


POLICY_FILE = "executive.npz"


def recording_policy(run: Path) -> Path | None:
    """The executive policy a run's graph moves the arm with (the cacla_motor node's
    choice within the run: RUN/executive.npz, else RUN/level1/motor/executive.npz), or None."""
    for p in (run / POLICY_FILE, run / "level1" / "motor" / POLICY_FILE):
        if p.is_file():
            return p
    return None


def adopt_policy(source: dict[str, Any], out: Path) -> Path | None:
    """A run trained on bags moves the arm as the graph that recorded them did: the
    recording run's executive policy (``source['executive_policy']``) is copied into
    ``out`` as executive.npz, which cacla_motor loads with the run. Returns the copy."""
    policy = source.get("executive_policy")
    if not policy:
        return None
    dest = out / POLICY_FILE
    tmp = out / (POLICY_FILE + ".tmp")
    try:
        shutil.copyfile(policy, tmp)
        os.replace(tmp, dest)
    except OSError as exc:
        raise SourceError(
            f"cannot copy the recording run's executive policy {policy} into {out}: {exc}"
        ) from None
    return dest
