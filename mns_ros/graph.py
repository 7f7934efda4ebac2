"""The node graph, declared once: every node's executable, default name, parameters,
input and output topics with their types, services, and whether it loads a trained run.

Everything that lists nodes or topics derives from this table or is checked against it
by a test: setup.py's console scripts, the launch file, ``config/mns.yaml``, ``mns up``,
the topics ``mns demo --record`` keeps, the client's subscriptions, ``mns bench graph``
and the README's node and topic tables (``python -m mns_ros.graph --markdown``). Adding
a node means one :class:`NodeSpec` in :data:`GRAPH` plus its module in
``mns_ros/nodes/``.

Topic names are relative (``f5/code``), so a namespace moves the whole graph; only
``/diagnostics`` (what diagnostic tools listen to) is absolute. This module is plain
Python with no imports from the package: setup.py loads it by path.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "ACTOR_TOPICS",
    "GRAPH",
    "TOPICS",
    "NodeSpec",
    "Param",
    "Topic",
    "node",
    "params_key",
    "select",
    "topics_of",
]

# Types, by their ROS name.
SPARSE_CODE = "mns_msgs/msg/SparseCode"
KEYPOINTS = "mns_msgs/msg/Keypoints"
GRASP_EVENT = "mns_msgs/msg/GraspEvent"
RECOGNITION = "mns_msgs/msg/Recognition"
JOINT_STATE = "sensor_msgs/msg/JointState"
IMAGE = "sensor_msgs/msg/Image"
POSE = "geometry_msgs/msg/PoseStamped"
CLOCK = "rosgraph_msgs/msg/Clock"
DIAGNOSTICS = "diagnostic_msgs/msg/DiagnosticArray"


# The largest serialized message a node takes of each type, checked before any work (an
# oversized message is dropped in microseconds and counted): generous for the graph's own
# messages (maps up to 64x64 units, robots with a hundred joints).
MAX_BYTES = {
    SPARSE_CODE: 65536,
    KEYPOINTS: 4096,
    GRASP_EVENT: 4096,
    RECOGNITION: 1024,
    JOINT_STATE: 65536,
    POSE: 1024,
    CLOCK: 256,
}


@dataclass(frozen=True)
class Topic:
    """A topic of the graph: its name (relative unless it starts with '/'), type, QoS
    profile (``stream``, ``events``, ``images``: mns_ros.ros.qos) and what it carries."""

    name: str
    type: str
    qos: str
    content: str
    record: bool = True  # kept by `mns demo --record` (the pictures are recomputable)
    learning: bool = False  # published only while the areas learn (mns develop)

    @property
    def max_bytes(self) -> int | None:
        return MAX_BYTES.get(self.type)


TOPICS: dict[str, Topic] = {
    t.name: t
    for t in (
        Topic("clock", CLOCK, "stream", "sim time, once per control step, back to 0 on reset"),
        Topic("joint_states", JOINT_STATE, "stream", "16 motor angles (rad), stamp = sim time"),
        Topic("demonstrator/joint_states", JOINT_STATE, "stream", "the demonstrator's angles"),
        Topic("arm/command", JOINT_STATE, "stream", "position targets by joint name"),
        Topic("demonstrator/arm/command", JOINT_STATE, "stream", "the demonstrator's targets"),
        Topic("arm/keypoints", KEYPOINTS, "stream", "20 points (world, m), actor, perspective"),
        Topic("arm/object_pose", POSE, "stream", "the active object in the robot's frame"),
        Topic("demonstrator/object_pose", POSE, "stream", "its object, in its own frame"),
        Topic("mns/grasp_event", GRASP_EVENT, "events", "START, END (steps), RESULT (success)"),
        Topic("stsp/input", KEYPOINTS, "stream", "40 retina values in [-1, 1] per step and view"),
        Topic("f5/code", SPARSE_CODE, "stream", "F5 code per step, then the final one"),
        Topic("stsp/code", SPARSE_CODE, "stream", "STSp code per step, then the final one"),
        Topic("f5/mirror", SPARSE_CODE, "stream", "mirror activity: F5 code evoked by sight"),
        Topic("stsp/expected", SPARSE_CODE, "stream", "STSp code the F5 code predicts"),
        Topic(
            "stsp/views",
            SPARSE_CODE,
            "stream",
            "learning: the final STSp codes of the other views of the robot's own grasps",
            learning=True,
        ),
        Topic(
            "f5/mirror/views", SPARSE_CODE, "stream", "learning: their mirror codes", learning=True
        ),
        Topic("stsa/code", SPARSE_CODE, "stream", "STSa code per step, then the final one"),
        Topic("mns/recognition", RECOGNITION, "events", "grasp type and scores, per step"),
        Topic("f5/activity", IMAGE, "images", "F5 activity picture (mono8)", record=False),
        Topic("stsp/activity", IMAGE, "images", "STSp activity picture", record=False),
        Topic("f5/mirror/activity", IMAGE, "images", "x^B picture", record=False),
        Topic("stsa/activity", IMAGE, "images", "STSa activity picture", record=False),
        Topic("/diagnostics", DIAGNOSTICS, "events", "per node: drops by cause, counters, matches"),
    )
}


# Each actor's arm on the topics: its joint states, its joint targets, its object's pose.
ACTOR_TOPICS: dict[str, dict[str, str]] = {
    "self": {"joints": "joint_states", "command": "arm/command", "object": "arm/object_pose"},
    "other": {
        "joints": "demonstrator/joint_states",
        "command": "demonstrator/arm/command",
        "object": "demonstrator/object_pose",
    },
}


@dataclass(frozen=True)
class Param:
    """A node parameter: default, description, and what values are allowed (checked by
    the node at start-up; mns_ros.nodes.params turns it into a ROS descriptor)."""

    name: str
    default: Any
    description: str
    range: tuple[float, float] | None = None  # inclusive, for numbers
    choices: tuple[str, ...] | None = None  # for strings

    def allowed(self) -> str:
        if self.range is not None:
            return f"{self.range[0]} .. {self.range[1]}"
        if self.choices:
            return "one of " + ", ".join(self.choices)
        return f"a {type(self.default).__name__}"


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph. ``executable`` is the console script (``ros2 run mns_ros
    EXECUTABLE``) and runs ``mns_ros.nodes.<module>:<entry>``; ``fixed`` are parameters
    the graph sets for this node (the MSOM's area)."""

    name: str
    module: str
    summary: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    params: tuple[Param, ...]
    services: tuple[str, ...] = ()
    fixed: dict[str, Any] = field(default_factory=dict)
    entry: str = "main"
    loads_run: bool = True

    @property
    def executable(self) -> str:
        return self.name

    @property
    def import_path(self) -> str:
        return f"mns_ros.nodes.{self.module}"

    def param(self, name: str) -> Param:
        return next(p for p in self.params if p.name == name)

    def defaults(self) -> dict[str, Any]:
        """Every parameter's value in this node: its default, or what the graph fixes."""
        return {p.name: self.fixed.get(p.name, p.default) for p in self.params}


RUN_DIR = Param("run_dir", "", "trained run directory (mns train --out); empty: the shipped run")


def _activity(activations: str, image_topic: str) -> tuple[Param, ...]:
    return (
        Param("publish_activations", True, f"fill SparseCode.activations with {activations}"),
        Param("activity_image", True, f"publish {image_topic} (sensor_msgs/Image mono8)"),
        Param("image_scale", 8, "pixels per unit side in the activity picture", range=(1, 64)),
    )


def _sequences(what: str) -> tuple[Param, ...]:
    """The limits of a node that cuts a stream into grasp sequences (nodes.gate)."""
    return (
        Param(
            "end_timeout",
            3.0,
            f"seconds to wait for a sequence's last {what} after its END",
            range=(0.01, 60.0),
        ),
        Param(
            "sequence_timeout",
            10.0,
            f"seconds without {what} after which a sequence that has no END is abandoned",
            range=(0.1, 3600.0),
        ),
        Param(
            "max_steps",
            400,
            "a sequence with more inputs than this is abandoned",
            range=(1, 100000),
        ),
        Param(
            "future_tolerance",
            10.0,
            "seconds of simulation time a stamp may run ahead of the clock; later ones are dropped",
            range=(0.0, 1e6),
        ),
    )


def _learning(model: str, extra: tuple[Param, ...] = ()) -> tuple[Param, ...]:
    """The parameters of a node whose model can learn as the robot grasps
    (mns_ros.pipeline.development; `mns develop` sets them)."""
    return (
        Param("learning", False, f"learn the {model} from the robot's own grasps as they complete"),
        Param(
            "from_scratch",
            True,
            f"learning starts from an untrained {model} (random "
            "weights from seed, the run's shape and parameters); false: from the run's",
        ),
        Param("seed", 0, "seed of the untrained weights and of the replay", range=(0, 2**31 - 1)),
        Param(
            "develop_grasps",
            300,
            "the development's length in own grasps (the schedule of "
            "mns_ros.pipeline.development.Schedule is over it)",
            range=(1, 1_000_000),
        ),
        *extra,
        Param(
            "checkpoint_dir",
            "",
            "where the learned model is written (atomically) every "
            "checkpoint_every own grasps and at shutdown; empty: nowhere",
        ),
        Param("checkpoint_every", 25, "own grasps between checkpoints", range=(1, 1_000_000)),
    )


_MSOM_PARAMS = (
    Param(
        "area",
        "F5",
        "which map: F5 (motor, from joint_states) or STSp (visual, from stsp/input)",
        choices=("F5", "STSp"),
    ),
    RUN_DIR,
    *_activity("the map's activity exp(-d)", "<area>/activity"),
    *_sequences("inputs"),
    *_learning(
        "map",
        (
            Param("replay", 100, "sequences the map remembers to present again", range=(1, 100000)),
            Param(
                "replay_per_grasp",
                40,
                "remembered sequences presented per own grasp",
                range=(0, 100000),
            ),
        ),
    ),
)

GRAPH: tuple[NodeSpec, ...] = (
    NodeSpec(
        "arm_sim",
        "arm_sim",
        "MuJoCo scene, one control step = one mj_step batch (80 ms)",
        inputs=("arm/command", "demonstrator/arm/command", "mns/grasp_event"),
        outputs=(
            "clock",
            "joint_states",
            "demonstrator/joint_states",
            "arm/keypoints",
            "arm/object_pose",
            "demonstrator/object_pose",
        ),
        services=("~/reset", "~/pause", "~/step", "~/place_object"),
        loads_run=False,
        params=(
            Param("demonstrator", True, "put the demonstrator (the other agent) in the scene"),
            Param("substeps", 40, "mj_step calls per control step (x 2 ms)", range=(1, 1000)),
            Param(
                "real_time_factor",
                1.0,
                "simulated s per wall s; 0: as fast as possible",
                range=(0.0, 1000.0),
            ),
            Param("start_paused", False, "start paused (advance with ~/step)"),
            Param(
                "lockstep",
                True,
                "during a grasp, step only once the motor has answered the latest state "
                "(the live grasp then equals the offline one however loaded the machine)",
            ),
            Param(
                "lockstep_timeout",
                1.0,
                "wall s to wait for the motor's answer before stepping without it",
                range=(0.01, 60.0),
            ),
        ),
    ),
    NodeSpec(
        "cacla_motor",
        "cacla_motor",
        "the trained CACLA reach + grasp policy performs a grasp for the robot or the demonstrator",
        inputs=(
            "joint_states",
            "demonstrator/joint_states",
            "arm/object_pose",
            "demonstrator/object_pose",
        ),
        outputs=("arm/command", "demonstrator/arm/command", "mns/grasp_event"),
        services=("~/request_grasp",),
        params=(
            Param(
                "run_dir",
                "",
                "trained run directory; its executive.npz (or level1/motor/"
                "executive.npz) is the policy if there is one (empty: the shipped run)",
            ),
            Param(
                "policy",
                "",
                "executive policy (executive.npz or a motor model directory); "
                "empty: the run's, else the packaged data/motor",
            ),
            Param(
                "home_steps",
                12,
                "control steps to bring the arm home before a grasp",
                range=(0, 1000),
            ),
            Param(
                "settle_steps",
                1,
                "control steps the placed object settles before the grasp",
                range=(1, 100),
            ),
            Param(
                "hold",
                1.0,
                "seconds the object is held after the grasp (success: >= 1 s at >= 5 cm)",
                range=(0.0, 30.0),
            ),
            Param(
                "seed",
                0,
                "seed of the random placements of requests that give none",
                range=(0, 2**31 - 1),
            ),
            Param(
                "place_object_service",
                "arm_sim/place_object",
                "the simulator's PlaceObject service (relative: in this node's namespace)",
            ),
            Param(
                "service_timeout",
                5.0,
                "seconds to wait for the simulator's services",
                range=(0.1, 120.0),
            ),
            Param(
                "service_retry",
                1.0,
                "seconds after which an unanswered PlaceObject request "
                "is sent again (a reply is lost when it races discovery)",
                range=(0.05, 60.0),
            ),
        ),
    ),
    NodeSpec(
        "camera",
        "camera",
        "projects the acting arm onto the right eye; a self grasp in all four perspectives",
        inputs=("arm/keypoints", "mns/grasp_event", "clock"),
        outputs=("stsp/input",),
        params=(RUN_DIR, *_sequences("keypoints")),
    ),
    NodeSpec(
        "f5",
        "msom",
        "motor MSOM + k-WTA (area F5): the robot's own grasps",
        inputs=("joint_states", "mns/grasp_event", "clock"),
        outputs=("f5/code", "f5/activity"),
        params=_MSOM_PARAMS,
        fixed={"area": "F5"},
        entry="main_f5",
    ),
    NodeSpec(
        "stsp",
        "msom",
        "visual MSOM + k-WTA (area STSp): every grasp seen",
        inputs=("stsp/input", "mns/grasp_event", "clock"),
        outputs=("stsp/code", "stsp/activity", "stsp/views"),
        params=_MSOM_PARAMS,
        fixed={"area": "STSp"},
        entry="main_stsp",
    ),
    NodeSpec(
        "bal_pf",
        "bal_pf",
        "PF BAL: backward = mirror code, forward = expected visual code",
        inputs=("stsp/code", "f5/code", "stsp/views", "mns/grasp_event"),
        outputs=("f5/mirror", "f5/mirror/activity", "stsp/expected", "f5/mirror/views"),
        params=(
            RUN_DIR,
            *_activity("x^B (mirror) and y^F (expected)", "f5/mirror/activity"),
            *_learning(
                "BAL net",
                (
                    Param("replay", 600, "code pairs remembered", range=(1, 1_000_000)),
                    Param(
                        "epochs_per_grasp",
                        3,
                        "presentations of a replay batch per own grasp",
                        range=(0, 10000),
                    ),
                    Param(
                        "batch",
                        400,
                        "pairs drawn from the replay memory per epoch (passes over it)",
                        range=(1, 1_000_000),
                    ),
                ),
            ),
        ),
    ),
    NodeSpec(
        "stsa",
        "stsa",
        "STSa on STSp + mirror codes; recognition from the mirror and STSa codes",
        inputs=(
            "stsp/code",
            "f5/mirror",
            "mns/grasp_event",
            "f5/code",
            "stsp/views",
            "f5/mirror/views",
        ),
        outputs=("stsa/code", "stsa/activity", "mns/recognition"),
        params=(
            RUN_DIR,
            Param(
                "recognize_from",
                "both",
                "which codes mns/recognition reads: mirror, stsa or both",
                choices=("mirror", "stsa", "both"),
            ),
            *_activity("STSa's activity a", "stsa/activity"),
            Param(
                "event_wait",
                2.0,
                "seconds a code may wait for its sequence's START",
                range=(0.01, 60.0),
            ),
            *_learning("STSa map and the read-out"),
        ),
    ),
)

# Executables beyond one per node: the generic MSOM (its area a parameter) and the CLI.
EXTRA_EXECUTABLES = {"msom": "mns_ros.nodes.msom:main", "mns": "mns_ros.cli:main"}


def node(name: str) -> NodeSpec:
    """The node of that name; ValueError naming the graph's nodes otherwise."""
    for spec in GRAPH:
        if spec.name == name:
            return spec
    raise ValueError(f"unknown node {name!r}; the graph has {', '.join(s.name for s in GRAPH)}")


def params_key(name: str) -> str:
    """The params file's section for node ``name``: ``/**/NAME``, so that it applies in any
    namespace."""
    return f"/**/{name}"


def select(names: list[str] | tuple[str, ...] | None) -> tuple[NodeSpec, ...]:
    """The nodes named (all for None or empty), in the graph's order."""
    if not names:
        return GRAPH
    unknown = [n for n in names if n not in {s.name for s in GRAPH}]
    if unknown:
        known = ", ".join(s.name for s in GRAPH)
        raise ValueError(f"unknown node {', '.join(unknown)}; the graph has {known}")
    return tuple(s for s in GRAPH if s.name in names)


def topics_of(specs: tuple[NodeSpec, ...] = GRAPH, record_only: bool = False) -> list[Topic]:
    """Every topic the nodes publish, in the declaration's order (``record_only``: only
    those ``mns demo --record`` keeps), plus /diagnostics."""
    published = {t for s in specs for t in s.outputs} | {"/diagnostics"}
    return [t for n, t in TOPICS.items() if n in published and (t.record or not record_only)]


def console_scripts() -> list[str]:
    """setup.py's console_scripts: one per node, plus the generic MSOM and ``mns``."""
    out = [f"{s.executable} = {s.import_path}:{s.entry}" for s in GRAPH]
    return out + [f"{name} = {target}" for name, target in EXTRA_EXECUTABLES.items()]


def markdown() -> str:
    """The README's node and topic tables."""
    lines = ["| node (executable) | does | in | out |", "|---|---|---|---|"]
    for s in GRAPH:
        extra = f"; services {', '.join(f'`{v}`' for v in s.services)}" if s.services else ""
        lines.append(
            f"| `{s.name}` | {s.summary}{extra} | {', '.join(f'`{t}`' for t in s.inputs)} | "
            f"{', '.join(f'`{t}`' for t in s.outputs)} |"
        )
    # the topics by type (what each carries, its QoS and publisher: docs/GRAPH.md#topics)
    by_type: dict[str, list[str]] = {}
    for t in topics_of():
        by_type.setdefault(t.type.replace("/msg/", "/"), []).append(f"`{t.name}`")
    lines += ["", "| type | topics |", "|---|---|"]
    lines += [f"| {k} | {', '.join(v)} |" for k, v in by_type.items()]
    return "\n".join(lines)


def update_readme(path: str) -> None:
    """Write the tables between the README's ``<!-- graph:begin -->`` and
    ``<!-- graph:end -->`` markers."""
    with open(path) as f:
        text = f.read()
    begin, end = "<!-- graph:begin -->", "<!-- graph:end -->"
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    with open(path, "w") as f:
        f.write(f"{head}{begin}\n{markdown()}\n{end}{tail}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--markdown"]:
        print(markdown())
    elif len(sys.argv) == 3 and sys.argv[1] == "--update-readme":
        update_readme(sys.argv[2])
    else:
        print(
            "usage: python -m mns_ros.graph --markdown | --update-readme README.md", file=sys.stderr
        )
        raise SystemExit(2)
