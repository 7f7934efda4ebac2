"""``cacla_motor``: the executive module (thesis 5.1.1) - the trained CACLA reach and grasp
actors (:class:`mns_ros.motor.executive.ExecutivePolicy`) drive the robot's arm, or the
demonstrator's, through one grasp on request, and announce the sequence.

``~/request_grasp`` (mns_msgs/RequestGrasp) accepts one grasp at a time and answers at
once with its sequence id. Then, one control step per joint state of the acting arm:
1. home: the arm is sent to its home posture for ``home_steps`` steps;
2. the object is placed (``/arm_sim/place_object``; for the demonstrator, where it
   stands; sent again after ``service_retry`` s without an answer) and left to settle for
   ``settle_steps`` steps;
3. the policy begins on the object as the arm sees it (``arm/object_pose``, in the
   actor's own frame; the first pose stamped after the placement) and the measured
   posture s_0; each state s_k gives the next targets on ``arm/command``
   (``demonstrator/arm/command``) until the policy is done;
   ``mns/grasp_event`` START is stamped with s_1, END with the last state s_n and
   ``steps`` = n: the sequence is the states s_1..s_n, exactly the rows the dataset
   records (mns_ros.motor.episode.run_grasp);
4. the object is held for ``hold`` seconds and the grasp judged: RESULT with success
   (lifted >= 5 cm and held >= 1 s).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np
from geometry_msgs.msg import PoseStamped
from mns_msgs.msg import GraspEvent
from mns_msgs.srv import PlaceObject, RequestGrasp
from sensor_msgs.msg import JointState

from ..data.dataset import GRASPS, PERSPECTIVES
from ..ros.motor_reports import ABANDONED, NOT_READY
from ..ros.qos import EVENTS, STREAM
from ._common import resolve_run_dir, time_msg
from .base import MnsNode, Param, StartupError, run
from .convert import joint_positions, stamp_ns

ACTORS = ("self", "other")
PREFIX = {"self": "", "other": "demonstrator/"}
OBJECT_TOPIC = {"self": "arm/object_pose", "other": "demonstrator/object_pose"}
POLICY_FILE = "executive.npz"


def policy_path(policy: str, run_dir: str) -> str:
    """The executive policy file: ``policy`` (a file or a motor model directory), else
    the run's (RUN_DIR/executive.npz, or RUN_DIR/level1/motor/executive.npz where
    ``mns train`` trained level 1), else the packaged motor model (repository data/motor)."""
    if policy:
        p = os.path.abspath(os.path.expanduser(policy))
        return os.path.join(p, POLICY_FILE) if os.path.isdir(p) else p
    run = resolve_run_dir(run_dir)
    candidates = [os.path.join(run, POLICY_FILE), os.path.join(run, "level1", "motor", POLICY_FILE)]
    try:
        from ..cli.dataset import default_model

        candidates.append(os.path.join(default_model(), POLICY_FILE))
    except ImportError:
        pass
    for c in candidates:
        if os.path.isfile(c):
            return c
    raise StartupError(
        f"no executive policy: none of {', '.join(candidates)} exists; train one "
        f"(mns motor train --out DIR) and pass -p policy:=DIR"
    )


@dataclass
class Job:
    seq: int
    grasp: str
    actor: str
    perspective: int
    placement: object  # mns_ros.sim.tasks.Placement
    phase: str = "home"  # home, place, settle, begin, run, hold
    k: int = 0  # steps in the phase
    n: int = 0  # steps of the sequence
    since: float = field(default_factory=time.monotonic)
    future: object = None
    request: object = None  # the PlaceObject request (sent again if unanswered)
    sent: float = 0.0  # when the latest PlaceObject request went out
    placed_ns: int = -1  # simulation time of the placement (its answer)
    rest_z: float = 0.0
    held: float = 0.0
    last_t: int = -1
    start_t: int = 0
    end_t: int = 0


class CaclaMotorNode(MnsNode):
    DEFAULT_NAME = "cacla_motor"
    PARAMS = (
        Param(
            "run_dir",
            "",
            "trained run directory; its executive.npz (or level1/motor/executive.npz) "
            "is the policy if there is one (empty: the shipped run)",
        ),
        Param(
            "policy",
            "",
            "executive policy (executive.npz or a motor model directory); empty: the "
            "run's, else the packaged data/motor",
        ),
        Param(
            "home_steps", 12, "control steps to bring the arm home before a grasp", range=(0, 1000)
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
            "place_object_service", "/arm_sim/place_object", "the simulator's PlaceObject service"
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
            "seconds after which an unanswered PlaceObject request is sent again "
            "(a reply is lost when it races the client's discovery)",
            range=(0.05, 60.0),
        ),
    )

    def __init__(self, name: str | None = None, **kwargs):
        super().__init__(name or self.DEFAULT_NAME, **kwargs)
        from ..models.io import ModelFileError
        from ..motor.executive import HOME, ExecutivePolicy
        from ..sim import kinematics as kin

        path = policy_path(self.p.policy, self.p.run_dir)
        try:
            self.policy = ExecutivePolicy.load(path)
        except (ModelFileError, OSError) as exc:
            raise StartupError(f"executive policy {path}: {exc}") from None
        self.policy.explore_reach = self.policy.explore_grasp = False
        self.home = HOME
        self.names = list(kin.JOINT_NAMES)
        self.rng = np.random.default_rng(self.p.seed)
        self.job: Job | None = None
        self.latest_q: dict[str, np.ndarray | None] = {a: None for a in ACTORS}
        self.latest_t: dict[str, int] = {a: 0 for a in ACTORS}
        self.pose: dict[str, tuple | None] = {a: None for a in ACTORS}  # (stamp, position, yaw)
        self.next_seq = (
            1 + (time.time_ns() // 100_000_000) % 2_000_000_000
        )  # unique across restarts
        self.pub_cmd = {
            a: self.create_publisher(JointState, f"{PREFIX[a]}arm/command", STREAM) for a in ACTORS
        }
        self.pub_event = self.create_publisher(GraspEvent, "mns/grasp_event", EVENTS)
        for a in ACTORS:
            self.create_subscription(
                JointState, f"{PREFIX[a]}joint_states", lambda m, a=a: self._on_joints(a, m), STREAM
            )
            self.create_subscription(
                PoseStamped, OBJECT_TOPIC[a], lambda m, a=a: self._on_pose(a, m), STREAM
            )
        self.place = self.create_client(PlaceObject, self.p.place_object_service)
        self.create_service(RequestGrasp, "~/request_grasp", self._request)
        self.get_logger().info(f"executive policy {path}")

    # --- requests ------------------------------------------------------------------------
    def _request(
        self, req: RequestGrasp.Request, res: RequestGrasp.Response
    ) -> RequestGrasp.Response:
        problem, placement = self._check_request(req)
        if problem:
            res.accepted, res.message = False, problem
            self.count("requests_refused")
            return res
        seq = self.next_seq
        self.next_seq += 1
        actor = ACTORS[req.actor]
        self.job = Job(seq, GRASPS[req.grasp], actor, int(req.perspective), placement)
        self.publish_command(actor, self.home, self.latest_t[actor])
        res.accepted, res.sequence_id = True, seq
        res.message = f"{GRASPS[req.grasp]} grasp by {actor}" + (
            f" at {req.perspective} deg" if actor == "other" else ""
        )
        self.count("requests_accepted")
        return res

    def _check_request(self, req: RequestGrasp.Request):
        from ..sim import tasks

        if self.job is not None:
            return f"busy with sequence {self.job.seq} ({self.job.grasp}, {self.job.actor})", None
        if req.grasp >= len(GRASPS):
            return f"grasp {req.grasp}: expected 0..{len(GRASPS) - 1}", None
        if req.actor >= len(ACTORS):
            return f"actor {req.actor}: expected 0 (SELF) or 1 (OTHER)", None
        if req.actor == RequestGrasp.Request.ACTOR_SELF and req.perspective != 0:
            return "the robot sees its own grasps from 0 deg (perspective must be 0 for SELF)", None
        if req.perspective not in PERSPECTIVES:
            return (
                f"perspective {req.perspective}: expected one of {', '.join(map(str, PERSPECTIVES))}",
                None,
            )
        actor = ACTORS[req.actor]
        if self.latest_q[actor] is None:
            return NOT_READY.format(
                who="robot" if actor == "self" else "demonstrator",
                topic=f"{PREFIX[actor]}joint_states",
                hint=" with demonstrator:=true" if actor == "other" else "",
            ), None
        grasp = GRASPS[req.grasp]
        if len(req.size) == 0:
            return None, tasks.sample_placement(grasp, self.rng)
        need = len(tasks.SIZE_RANGES[grasp])
        values = [req.position.x, req.position.y, req.yaw, *req.size]
        if len(req.size) != need or not np.isfinite(values).all() or min(req.size) <= 0:
            return (
                f"size of a {grasp} object: {need} positive values (or none for a random placement)",
                None,
            )
        return None, tasks.Placement(
            grasp,
            (float(req.position.x), float(req.position.y)),
            tuple(float(v) for v in req.size),
            float(req.yaw),
        )

    # --- inputs --------------------------------------------------------------------------
    def _on_pose(self, actor: str, msg: PoseStamped) -> None:
        p, o = msg.pose.position, msg.pose.orientation
        values = np.array([p.x, p.y, p.z, o.w, o.x, o.y, o.z])
        if not np.isfinite(values).all():
            self.drop("nan", f"{OBJECT_TOPIC[actor]} holds NaN or infinite values")
            return
        if abs(np.linalg.norm(values[3:]) - 1.0) > 1e-3:
            self.drop(
                "bad_quaternion",
                f"{OBJECT_TOPIC[actor]} orientation is not a unit quaternion "
                f"(norm {np.linalg.norm(values[3:]):.3g})",
            )
            return
        yaw = float(np.arctan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z)))
        self.pose[actor] = (stamp_ns(msg.header.stamp), np.array([p.x, p.y, p.z]), yaw)

    def _on_joints(self, actor: str, msg: JointState) -> None:
        q = self.parse(joint_positions, msg, self.names)
        if q is None:
            return
        t = stamp_ns(msg.header.stamp)
        self.latest_q[actor], self.latest_t[actor] = q, t
        job = self.job
        if job is None or job.actor != actor:
            return
        if t < job.last_t:
            self._abort(job, "the simulator was reset")
            return
        dt = (t - job.last_t) / 1e9 if job.last_t >= 0 else 0.0
        job.last_t = t
        self._advance(job, q, t, dt)

    # --- one grasp -----------------------------------------------------------------------
    def _advance(self, job: Job, q: np.ndarray, t: int, dt: float) -> None:
        from ..motor.episode import HOLD_MIN, LIFT_MIN
        from ..motor.executive import ObjectInfo

        job.k += 1
        if job.phase == "home":
            if job.k >= self.p.home_steps:
                self._place(job)
        elif job.phase == "place":
            if job.future.done():
                try:
                    result = job.future.result()
                except Exception as exc:
                    self._abort(job, f"{self.p.place_object_service} failed: {exc}")
                    return
                if result is None or not result.success:
                    self._abort(
                        job,
                        f"the simulator refused the object: {getattr(result, 'message', 'no answer')}",
                    )
                    return
                job.placed_ns = stamp_ns(result.sim_time)
                job.phase, job.k, job.since = "settle", 0, time.monotonic()
            elif time.monotonic() - job.since > self.p.service_timeout:
                self._abort(
                    job,
                    f"{self.p.place_object_service} did not answer within {self.p.service_timeout:g} s",
                )
            elif time.monotonic() - job.sent > self.p.service_retry:
                # placing again is harmless before the grasp; the answer to either will do
                self.count("place_retries")
                self._call_place(job)
        elif job.phase == "settle":
            if job.k >= self.p.settle_steps:
                job.phase, job.k = "begin", 0
        elif job.phase == "begin":  # s_0: the policy starts here
            pose = self.pose[job.actor]
            if pose is None or pose[0] <= job.placed_ns:
                # topics are not ordered with each other: the pose of the new object may
                # come after joint states stamped later; never start on the previous one
                if time.monotonic() - job.since > self.p.service_timeout:
                    self._abort(
                        job,
                        f"no pose of the placed object on {OBJECT_TOPIC[job.actor]} "
                        f"within {self.p.service_timeout:g} s",
                    )
                return
            _, position, yaw = pose
            self.policy.begin(
                ObjectInfo(job.grasp, position, np.asarray(job.placement.size), yaw), q
            )
            cmd = self.policy.step(q)
            if self.policy.done:
                self._abort(job, "the policy was done before its first step")
                return
            self.publish_command(job.actor, cmd, t)
            job.rest_z = float(position[2])
            job.phase, job.k = "run", 0
        elif job.phase == "run":  # s_1 .. s_n
            job.n += 1
            if job.n == 1:
                job.start_t = t
                self._event(job, GraspEvent.PHASE_START, t)
            cmd = self.policy.step(q)
            if self.policy.done:
                self._event(job, GraspEvent.PHASE_END, t)
                job.end_t = t
                job.phase, job.k = "hold", 0
                if self.p.hold == 0.0:
                    self._finish(job, False)
            else:
                self.publish_command(job.actor, cmd, t)
        elif job.phase == "hold":
            pose = self.pose[job.actor]
            height = (pose[1][2] - job.rest_z) if pose is not None else 0.0
            job.held = job.held + dt if height >= LIFT_MIN else 0.0
            if job.k * dt >= self.p.hold - 1e-9 or job.k >= 10_000:
                self._finish(job, job.held >= HOLD_MIN - 1e-9)

    def _place(self, job: Job) -> None:
        if not self.place.service_is_ready():
            if time.monotonic() - job.since > self.p.service_timeout:
                self._abort(job, f"no {self.p.place_object_service} service (is arm_sim running?)")
            return
        pl = job.placement
        req = PlaceObject.Request(
            grasp=GRASPS.index(job.grasp),
            actor=ACTORS.index(job.actor),
            perspective=job.perspective if job.actor == "other" else 0,
            yaw=pl.yaw,
        )
        req.position.x, req.position.y = float(pl.xy[0]), float(pl.xy[1])
        req.size = [float(v) for v in pl.size]
        job.request = req
        job.phase, job.k, job.since = "place", 0, time.monotonic()
        self._call_place(job)

    def _call_place(self, job: Job) -> None:
        if job.future is not None:
            self.place.remove_pending_request(job.future)  # its answer was lost
        job.future = self.place.call_async(job.request)
        job.sent = time.monotonic()

    def _finish(self, job: Job, success: bool) -> None:
        self._event(job, GraspEvent.PHASE_RESULT, job.end_t, success)
        self.count("grasps")
        self.count("grasps_successful" if success else "grasps_failed")
        self.get_logger().info(
            f"sequence {job.seq}: {job.grasp} by {job.actor}"
            f"{f' at {job.perspective} deg' if job.actor == 'other' else ''}, "
            f"{job.n} steps, {'success' if success else 'no success'}"
        )
        self.job = None

    def _abort(self, job: Job, why: str) -> None:
        self.get_logger().warning(
            ABANDONED.format(seq=job.seq, grasp=job.grasp, actor=job.actor, why=why)
        )
        self.count("grasps_abandoned")
        self.job = None

    # --- outputs -------------------------------------------------------------------------
    def publish_command(self, actor: str, q: np.ndarray, t: int) -> None:
        """Targets computed from the state stamped ``t`` (the command carries that stamp)."""
        msg = JointState(name=self.names, position=np.asarray(q, dtype=float).tolist())
        msg.header.stamp = time_msg(t)
        self.pub_cmd[actor].publish(msg)

    def _event(self, job: Job, phase: int, t: int, success: bool = False) -> None:
        ev = GraspEvent(
            phase=phase,
            grasp=GRASPS.index(job.grasp),
            actor=ACTORS.index(job.actor),
            perspective=job.perspective if job.actor == "other" else 0,
            sequence_id=job.seq,
            steps=job.n if phase != GraspEvent.PHASE_START else 0,
            success=success,
        )
        ev.header.stamp = time_msg(t)
        ev.header.frame_id = ACTORS[ev.actor]
        self.pub_event.publish(ev)


def main(args=None) -> int:
    return run(CaclaMotorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
