"""What several nodes share: the run directory parameter, simulation-time stamps, grasp
event checks, and :class:`GatedStream`, which drives a :class:`~mns_ros.nodes.gate.SequenceGate`
from a node's event and stream subscriptions."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from contextlib import contextmanager
from typing import Any

from builtin_interfaces.msg import Time
from mns_msgs.msg import GraspEvent

from ..data.dataset import GRASPS, PERSPECTIVES
from .base import MnsNode, Param, StartupError
from .convert import BadMessage, stamp_ns
from .gate import Final, GateError, Reset, SequenceGate, Step

SHIPPED_RUN = os.path.join("runs", "default")
PHASES = (GraspEvent.PHASE_START, GraspEvent.PHASE_END, GraspEvent.PHASE_RESULT)


def activity_params(activations: str, image_topic: str) -> tuple[Param, ...]:
    """The parameters every map node has for showing its activity: ``activations`` says
    what fills SparseCode.activations, ``image_topic`` where the mono8 picture goes."""
    return (
        Param("publish_activations", True, f"fill SparseCode.activations with {activations}"),
        Param("activity_image", True, f"publish {image_topic} (sensor_msgs/Image mono8)"),
        Param("image_scale", 8, "pixels per unit side in the activity picture", range=(1, 64)),
    )


# --- the trained run ---------------------------------------------------------------------
def shipped_run_dir() -> str:
    """The run the repository ships (made by ``mns train``): ``runs/default`` of a source
    checkout, else the installed ``share/mns_ros/runs/default``."""
    from .graph import share_path

    return share_path(SHIPPED_RUN)


def resolve_run_dir(value: str) -> str:
    return os.path.abspath(os.path.expanduser(value)) if value else shipped_run_dir()


def _check_run_dir(value: str) -> str | None:
    path = resolve_run_dir(value)
    if not os.path.isdir(path):
        what = f"the shipped run {path} is not there" if not value else f"no such directory {path}"
        return f"{what}; allowed: a run directory made by `mns train --out DIR` (empty: the shipped run)"
    return None


RUN_DIR = Param(
    "run_dir",
    "",
    "trained run directory (mns train --out); empty: the shipped run",
    check=_check_run_dir,
)


def run_dir(node: MnsNode):
    """The node's trained run (a RunDir of its ``run_dir`` parameter)."""
    from ..pipeline.rundir import RunDir

    return RunDir(resolve_run_dir(node.p.run_dir))


@contextmanager
def loading():
    """Model loading at start-up: a missing or damaged run file (RunDirError) or model file
    stops the node with that message."""
    from ..models.io import ModelFileError
    from ..pipeline.rundir import RunDirError

    try:
        yield
    except (RunDirError, ModelFileError) as exc:
        raise StartupError(str(exc)) from None


# --- stamps ------------------------------------------------------------------------------
def time_msg(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def seconds_to_ns(t: float) -> int:
    return int(round(t * 1e9))


# --- grasp events ------------------------------------------------------------------------
def check_event(msg: GraspEvent) -> GraspEvent:
    """``msg``, or BadMessage naming the first field of a GraspEvent that is out of its range."""
    if msg.phase not in PHASES:
        raise BadMessage(
            "bad_event", f"GraspEvent phase {msg.phase}, expected 0 (START), 1 (END) or 2 (RESULT)"
        )
    if msg.grasp >= len(GRASPS):
        raise BadMessage(
            "bad_event", f"GraspEvent grasp {msg.grasp}, expected 0..{len(GRASPS) - 1}"
        )
    if msg.actor > GraspEvent.ACTOR_OTHER:
        raise BadMessage(
            "bad_event", f"GraspEvent actor {msg.actor}, expected 0 (SELF) or 1 (OTHER)"
        )
    if msg.perspective not in PERSPECTIVES:
        raise BadMessage(
            "bad_event",
            f"GraspEvent perspective {msg.perspective}, expected one of "
            f"{', '.join(map(str, PERSPECTIVES))}",
        )
    if msg.sequence_id == 0:
        raise BadMessage("bad_event", "GraspEvent sequence_id 0 (ids start at 1)")
    return msg


class GatedStream:
    """One stream topic cut into grasp sequences by the grasp events (SequenceGate).

    ``handler`` gets the gate's actions: ``on_reset(seq, event)``, ``on_step(seq, step,
    stamp_ns, payload)`` and ``on_final(final)`` (``final.info`` is the START event).
    ``want(event)`` chooses the sequences this stream takes part in (F5: the robot's own);
    ``accepts(event, payload)`` which inputs of the stream belong to such a sequence (STSp:
    the sequence's actor and perspective). Bad events are dropped and counted by the node.
    Stamps that go back in time (the simulator was reset, a bag is played again) start a
    new timeline. An END whose inputs do not all come is settled after ``end_timeout`` s."""

    def __init__(
        self,
        node: MnsNode,
        handler,
        end_timeout: float,
        want: Callable[[GraspEvent], bool] = lambda ev: True,
        accepts: Callable[[GraspEvent, Any], bool] = lambda ev, payload: True,
        buffer: int = 512,
    ):
        self.node = node
        self.handler = handler
        self.want = want
        self.end_timeout = end_timeout
        self.gate = SequenceGate(buffer=buffer, accepts=accepts)
        self._last_start_ns = -1
        self._waiting_since: float | None = None
        node.create_timer(min(0.1, end_timeout / 2), self._expire)

    def event(self, msg: GraspEvent) -> None:
        if self.node.parse(check_event, msg) is None:
            return
        if msg.phase == GraspEvent.PHASE_RESULT or not self.want(msg):
            return
        t = stamp_ns(msg.header.stamp)
        try:
            if msg.phase == GraspEvent.PHASE_START:
                if t < self._last_start_ns:
                    self._new_timeline("a START stamped before the previous one")
                self._last_start_ns = t
                actions = self.gate.on_start(int(msg.sequence_id), t, msg)
            else:
                actions = self.gate.on_end(int(msg.sequence_id), t, int(msg.steps))
        except GateError as exc:
            self.node.drop(exc.cause, str(exc))
            return
        self._dispatch(actions)

    def input(self, t: int, payload: Any) -> None:
        if t < self.gate.last_input_ns:
            self._new_timeline(
                f"an input stamped {t / 1e9:.3f} s after one at "
                f"{self.gate.last_input_ns / 1e9:.3f} s"
            )
        self._dispatch(self.gate.on_input(t, payload))

    def _new_timeline(self, why: str) -> None:
        pending = len(self.gate._windows)
        self.gate.clear()
        self._last_start_ns = -1
        self._waiting_since = None
        self.node.count("time_resets")
        self.node.get_logger().info(
            f"time went back ({why}): a new timeline; {pending} open sequence(s) dropped"
        )

    def _dispatch(self, actions: list) -> None:
        for a in actions:
            if isinstance(a, Reset):
                self.handler.on_reset(a.seq, a.info)
            elif isinstance(a, Step):
                self.handler.on_step(a.seq, a.step, a.stamp_ns, a.payload)
            elif isinstance(a, Final):
                self.node.count("sequences")
                if not a.complete:
                    self.node.count("sequences_incomplete")
                    self.node.get_logger().warning(
                        f"sequence {a.seq}: {a.steps} of {a.expected if a.expected is not None else '?'} "
                        f"step input(s) arrived; its final code is made from those"
                    )
                if a.retracted:
                    self.node.count("steps_retracted", a.retracted)
                self.handler.on_final(a)
        self._waiting_since = (
            (self._waiting_since or time.monotonic()) if self.gate.waiting_since_end else None
        )

    def _expire(self) -> None:
        if (
            self._waiting_since is not None
            and time.monotonic() - self._waiting_since >= self.end_timeout
        ):
            self._waiting_since = None
            self._dispatch(self.gate.expire())
