"""One requested grasp, performed by the executive policy one control step at a time
(pure Python: the ``cacla_motor`` node feeds it joint states and carries out its actions).

Phases, one per joint state of the acting arm:
1. ``home``: the arm is sent to its start posture (home, or the request's) and held
   there for ``home_steps`` steps;
2. ``place``: the object is placed (a :class:`Place` action, sent again after
   ``service_retry`` s without an answer; abandoned after ``service_timeout`` s);
3. ``settle``: the placed object settles for ``settle_steps`` steps;
4. ``begin``: the policy starts on the object's first pose stamped after the placement
   (topics are not ordered with each other: never start on the previous object's pose)
   and the measured posture s_0;
5. ``run``: each state s_k gives the next targets until the policy is done. START is
   stamped with s_1, END with the last state s_n and ``steps`` = n: the sequence is the
   states s_1..s_n, exactly the rows a dataset records (mns_ros.motor.episode.run_grasp);
6. ``hold``: the object is held for ``hold`` s and the grasp judged (lifted >= 5 cm and
   held >= 1 s) as the offline episode judges it: on the object's poses stamped after
   END, each one matched to its own state's time (a pose arrives after the joint state of
   the same step, so judging by the latest pose per state would lag one step behind):
   RESULT with the success, stamped as END. Without poses it is judged on what came
   after ``hold`` + HOLD_GRACE s of simulated time.
Every state of the acting arm is answered with a :class:`Command` (the targets held
outside ``run``), so a simulator in lockstep can wait for each answer.
A state stamped before the previous one means the simulator was reset: abandoned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..body import HOME
from .episode import HOLD_MIN, LIFT_MIN
from .executive import ExecutivePolicy, ObjectInfo

__all__ = ["Abandon", "Command", "Event", "GraspJob", "JobConfig", "Place"]

NS = 1_000_000_000
HOLD_GRACE = 0.5  # s of simulated time the hold waits for late poses


@dataclass(frozen=True)
class JobConfig:
    home_steps: int = 12
    settle_steps: int = 1
    hold: float = 1.0  # s
    service_timeout: float = 5.0  # s
    service_retry: float = 1.0  # s


@dataclass(frozen=True)
class Command:
    """Publish these targets for the acting arm, stamped ``t`` (the state they answer)."""

    q: np.ndarray
    t: int


@dataclass(frozen=True)
class Place:
    """Ask the simulator to place the object (again, if ``retry``)."""

    retry: bool = False


@dataclass(frozen=True)
class Event:
    """Announce a phase of the sequence: 'start', 'end' or 'result' (with ``success``)."""

    phase: str
    t: int
    steps: int
    success: bool = False


@dataclass(frozen=True)
class Abandon:
    """The grasp cannot go on; the job is over without an END or RESULT."""

    why: str
    phase: str  # the job's phase when it gave up


class GraspJob:
    """``state(q, t, pose, now)`` per joint state of the acting arm and
    ``object_pose(pose)`` per pose of its object return the actions they call for;
    ``placed(sim_time_ns, now)`` or ``place_failed(why)`` report the simulator's answer to
    a :class:`Place`. ``pose`` is the latest object pose (stamp ns, position, yaw) in the
    actor's frame, or None; ``now`` a monotonic wall clock in seconds."""

    def __init__(
        self,
        seq: int,
        placement,
        actor: str,
        perspective: int,
        policy: ExecutivePolicy,
        config: JobConfig,
        now: float,
        object_topic: str = "the object pose topic",
        start: np.ndarray | None = None,
    ):
        self.seq = seq
        self.placement = placement
        self.grasp = placement.grasp
        self.actor = actor
        self.perspective = perspective
        self.policy = policy
        self.config = config
        self.object_topic = object_topic
        self.phase = "home"
        self.k = 0  # steps in the phase
        self.n = 0  # steps of the sequence
        self.since = now  # when the phase began (wall)
        self.sent = now  # when the latest Place went out
        self.placed_ns = -1
        self.rest_z = 0.0
        self.held = 0.0
        self.held_t = 0  # stamp of the latest pose the hold counted
        self.last_t = -1
        self.start_t = 0
        self.end_t = 0
        self.success: bool | None = None
        self.abandoned: str | None = None
        self.start = np.array(HOME if start is None else start, dtype=float)
        self.target = self.start.copy()  # the targets held outside the run phase

    @property
    def done(self) -> bool:
        return self.phase == "done"

    def first_command(self, t: int) -> list:
        """The start posture, sent as soon as the request is accepted."""
        return [Command(self.start.copy(), t)]

    # --- the simulator's answers ---------------------------------------------------------
    def placed(self, sim_time_ns: int, now: float) -> None:
        if self.phase != "place":
            return
        self.placed_ns = int(sim_time_ns)
        self._enter("settle", now)

    def place_failed(self, why: str) -> list:
        return self._abandon(why) if self.phase == "place" else []

    # --- one control step ----------------------------------------------------------------
    def state(self, q: np.ndarray, t: int, pose, now: float) -> list:
        if self.done:
            return []
        actions = self._step(q, t, pose, now)
        if not self.done and not any(isinstance(a, Command) for a in actions):
            actions.append(Command(self.target, t))
        return actions

    def _step(self, q: np.ndarray, t: int, pose, now: float) -> list:
        if t < self.last_t:
            return self._abandon("the simulator was reset")
        self.last_t = t
        self.k += 1
        c = self.config
        if self.phase == "home":
            if self.k >= c.home_steps:
                self._enter("place", now)
                self.sent = now
                return [Place()]
        elif self.phase == "place":
            if now - self.since > c.service_timeout:
                return self._abandon(
                    f"the simulator did not place the object within {c.service_timeout:g} s"
                )
            if now - self.sent > c.service_retry:
                # placing again is harmless before the grasp; the answer to either will do
                self.sent = now
                return [Place(retry=True)]
        elif self.phase == "settle":
            if self.k >= c.settle_steps:
                self._enter("begin", now)
        elif self.phase == "begin":
            return self._begin(q, t, pose, now)
        elif self.phase == "run":
            return self._run(q, t)
        elif self.phase == "hold":
            if (t - self.end_t) / NS >= c.hold + HOLD_GRACE:
                return self._finish(self.held >= HOLD_MIN - 1e-9)
        return []

    def object_pose(self, pose) -> list:
        """One object pose (stamp ns, position, yaw) of the acting arm's object: during
        the hold each new one counts ``held`` on, and the last one due judges the grasp."""
        if self.phase != "hold" or pose[0] <= self.held_t:
            return []
        t = pose[0]
        dt = (t - self.held_t) / NS
        self.held_t = t
        height = pose[1][2] - self.rest_z
        self.held = self.held + dt if height >= LIFT_MIN else 0.0
        if (t - self.end_t) / NS >= self.config.hold - 1e-9:
            return self._finish(self.held >= HOLD_MIN - 1e-9)
        return []

    def _begin(self, q, t, pose, now) -> list:
        if pose is None or pose[0] <= self.placed_ns:
            if now - self.since > self.config.service_timeout:
                return self._abandon(
                    f"no pose of the placed object on {self.object_topic} within "
                    f"{self.config.service_timeout:g} s"
                )
            return []
        _, position, yaw = pose
        size = np.asarray(self.placement.size)
        self.policy.begin(ObjectInfo(self.grasp, position, size, yaw), q)
        cmd = self.policy.step(q)
        if self.policy.done:
            return self._abandon("the policy was done before its first step")
        self.rest_z = float(position[2])
        self._enter("run", now)
        self.target = cmd
        return [Command(cmd, t)]

    def _run(self, q, t) -> list:
        out = []
        self.n += 1
        if self.n == 1:
            self.start_t = t
            out.append(Event("start", t, 0))
        cmd = self.policy.step(q)
        if not self.policy.done:
            self.target = cmd
            return out + [Command(cmd, t)]
        out.append(Event("end", t, self.n))
        self.end_t = t
        self.phase, self.k, self.held_t = "hold", 0, t
        if self.config.hold == 0.0:
            out += self._finish(False)
        return out

    def _finish(self, success: bool) -> list:
        self.success = success
        self.phase = "done"
        return [Event("result", self.end_t, self.n, success)]

    def _abandon(self, why: str) -> list:
        phase, self.phase, self.abandoned = self.phase, "done", why
        return [Abandon(why, phase)]

    def _enter(self, phase: str, now: float) -> None:
        self.phase, self.k, self.since = phase, 0, now
