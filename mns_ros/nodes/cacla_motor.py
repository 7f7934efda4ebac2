"""``cacla_motor``: the executive module (thesis 5.1.1) - the trained CACLA reach and grasp
actors (:class:`mns_ros.motor.executive.ExecutivePolicy`) drive the robot's arm, or the
demonstrator's, through one grasp on request, and announce the sequence.

``~/request_grasp`` (mns_msgs/RequestGrasp) accepts one grasp at a time and answers at
once with its sequence id; then :class:`mns_ros.motor.job.GraspJob` runs it, one control
step per joint state of the acting arm (its docstring has the phases), and this node
carries out what the job asks: joint targets on ``arm/command`` (``demonstrator/arm/
command``), the object placed through the simulator's PlaceObject service, START, END
and RESULT on ``mns/grasp_event``. A grasp given up is a fixed-form warning on /rosout
(mns_ros.ros.motor_reports.ABANDONED) that clients read.
"""

from __future__ import annotations

import os
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from mns_msgs.msg import GraspEvent
from mns_msgs.srv import PlaceObject, RequestGrasp
from sensor_msgs.msg import JointState

from ..body import ACTORS, GRASPS, JOINT_NAMES
from ..graph import ACTOR_TOPICS, node
from ..models.io import ModelFileError
from ..motor.executive import HI, LO, ExecutivePolicy
from ..motor.job import Abandon, Command, Event, GraspJob, JobConfig, Place
from ..paths import default_motor_dir, resolve_run_dir
from ..ros.motor_reports import ABANDONED, NOT_READY
from ..ros.stamps import stamp_ns, time_msg
from ..sim import tasks
from .errors import StartupError
from .messages import joint_positions
from .node import MnsNode, run

POLICY_FILE = "executive.npz"
PHASES = {
    "start": GraspEvent.PHASE_START,
    "end": GraspEvent.PHASE_END,
    "result": GraspEvent.PHASE_RESULT,
    "abandoned": GraspEvent.PHASE_ABANDONED,
}


def policy_path(policy: str, run_dir: str) -> str:
    """The executive policy file: ``policy`` (a file or a motor model directory), else
    the run's (RUN_DIR/executive.npz, or RUN_DIR/level1/motor/executive.npz where
    ``mns train`` trained level 1), else the packaged motor model (repository data/motor)."""
    if policy:
        p = os.path.abspath(os.path.expanduser(policy))
        return os.path.join(p, POLICY_FILE) if os.path.isdir(p) else p
    run = resolve_run_dir(run_dir)
    candidates = [
        os.path.join(run, POLICY_FILE),
        os.path.join(run, "level1", "motor", POLICY_FILE),
        os.path.join(default_motor_dir(), POLICY_FILE),
    ]
    for c in candidates:
        if os.path.isfile(c):
            return c
    raise StartupError(
        f"no executive policy: none of {', '.join(candidates)} exists; train one "
        f"(mns motor train --out DIR) and pass -p policy:=DIR"
    )


def object_pose(msg: PoseStamped) -> tuple[int, np.ndarray, float] | str:
    """(stamp ns, position, yaw) of an object pose, or what is wrong with it."""
    p, o = msg.pose.position, msg.pose.orientation
    values = np.array([p.x, p.y, p.z, o.w, o.x, o.y, o.z])
    if not np.isfinite(values).all():
        return "holds NaN or infinite values"
    norm = np.linalg.norm(values[3:])
    if abs(norm - 1.0) > 1e-3:
        return f"orientation is not a unit quaternion (norm {norm:.3g})"
    yaw = float(np.arctan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y * o.y + o.z * o.z)))
    return stamp_ns(msg.header.stamp), np.array([p.x, p.y, p.z]), yaw


class CaclaMotorNode(MnsNode):
    def __init__(self, **kwargs):
        super().__init__(node("cacla_motor"), **kwargs)
        path = policy_path(self.p.policy, self.p.run_dir)
        try:
            self.policy = ExecutivePolicy.load(path)
        except (ModelFileError, OSError) as exc:
            raise StartupError(f"executive policy {path}: {exc}") from None
        self.policy.explore_reach = self.policy.explore_grasp = False
        self.config = JobConfig(
            self.p.home_steps,
            self.p.settle_steps,
            self.p.hold,
            self.p.service_timeout,
            self.p.service_retry,
        )
        self.names = list(JOINT_NAMES)
        self.rng = np.random.default_rng(self.p.seed)
        self.job: GraspJob | None = None
        self.future = None  # the latest PlaceObject call
        self.latest_q: dict[str, np.ndarray | None] = {a: None for a in ACTORS}
        self.latest_t: dict[str, int] = {a: 0 for a in ACTORS}
        self.pose: dict[str, tuple | None] = {a: None for a in ACTORS}  # (stamp, position, yaw)
        self.next_seq = (
            1 + (time.time_ns() // 100_000_000) % 2_000_000_000
        )  # unique across restarts
        self.pub_cmd = {a: self.publisher(ACTOR_TOPICS[a]["command"]) for a in ACTORS}
        self.pub_event = self.publisher("mns/grasp_event")
        for a in ACTORS:
            self.subscription(ACTOR_TOPICS[a]["joints"], lambda m, a=a: self._on_joints(a, m))
            self.subscription(ACTOR_TOPICS[a]["object"], lambda m, a=a: self._on_pose(a, m))
        self.place = self.create_client(PlaceObject, self.p.place_object_service)
        self.create_service(RequestGrasp, "~/request_grasp", self._request)
        self.get_logger().info(f"executive policy {path}")

    # --- requests ------------------------------------------------------------------------
    def _request(self, req: RequestGrasp.Request, res: RequestGrasp.Response):
        problem, placement = self._check_request(req)
        start = None
        if not problem:
            problem, start = self._check_start(req.start)
        if problem:
            res.accepted, res.message = False, problem
            self.count("requests_refused")
            return res
        seq = self.next_seq
        self.next_seq += 1
        actor = ACTORS[req.actor]
        self.job = GraspJob(
            seq,
            placement,
            actor,
            int(req.perspective),
            self.policy,
            self.config,
            time.monotonic(),
            ACTOR_TOPICS[actor]["object"],
            start,
        )
        self._do(self.job, self.job.first_command(self.latest_t[actor]))
        res.accepted, res.sequence_id = True, seq
        where = f" at {req.perspective} deg" if actor == "other" else ""
        res.message = f"{GRASPS[req.grasp]} grasp by {actor}{where}"
        self.count("requests_accepted")
        return res

    def _check_request(self, req: RequestGrasp.Request):
        if self.job is not None:
            return f"busy with sequence {self.job.seq} ({self.job.grasp}, {self.job.actor})", None
        if req.grasp >= len(GRASPS):
            return f"grasp {req.grasp}: expected 0..{len(GRASPS) - 1}", None
        if req.actor >= len(ACTORS):
            return f"actor {req.actor}: expected 0 (SELF) or 1 (OTHER)", None
        if req.actor == RequestGrasp.Request.ACTOR_SELF and req.perspective != 0:
            return "the robot sees its own grasps from 0 deg (perspective must be 0 for SELF)", None
        if not 0 <= req.perspective < 360:
            return f"perspective {req.perspective}: expected 0..359 deg", None
        actor = ACTORS[req.actor]
        if self.latest_q[actor] is None:
            return NOT_READY.format(
                who="robot" if actor == "self" else "demonstrator",
                topic=ACTOR_TOPICS[actor]["joints"],
                hint=" with demonstrator:=true" if actor == "other" else "",
            ), None
        grasp = GRASPS[req.grasp]
        if len(req.size) == 0:
            return None, tasks.sample_placement(grasp, self.rng)
        need = len(tasks.SIZE_RANGES[grasp])
        values = [req.position.x, req.position.y, req.yaw, *req.size]
        if len(req.size) != need or not np.isfinite(values).all() or min(req.size) <= 0:
            return f"size of a {grasp} object: {need} positive values (or none for random)", None
        xy = (float(req.position.x), float(req.position.y))
        size = tuple(float(v) for v in req.size)
        return None, tasks.Placement(grasp, xy, size, float(req.yaw))

    def _check_start(self, start):
        """The request's start posture (None: home), or why it is refused."""
        if len(start) == 0:
            return None, None
        q = np.asarray(start, dtype=float)
        if len(q) != len(JOINT_NAMES) or not np.isfinite(q).all():
            return f"start: {len(JOINT_NAMES)} finite joint angles (rad) or none for home", None
        out = [JOINT_NAMES[j] for j in np.flatnonzero((q < LO - 1e-9) | (q > HI + 1e-9))]
        if out:
            return f"start: {', '.join(out)} outside the joint limits", None
        return None, q

    # --- inputs --------------------------------------------------------------------------
    def _on_pose(self, actor: str, msg: PoseStamped) -> None:
        pose = object_pose(msg)
        if isinstance(pose, str):
            cause = "nan" if "NaN" in pose else "bad_quaternion"
            self.drop(cause, f"{ACTOR_TOPICS[actor]['object']} {pose}")
            return
        self.pose[actor] = pose
        job = self.job
        if job is not None and job.actor == actor:
            self._do(job, job.object_pose(pose))

    def _on_joints(self, actor: str, msg: JointState) -> None:
        q = self.parse(joint_positions, msg, self.names)
        if q is None:
            return
        t = stamp_ns(msg.header.stamp)
        self.latest_q[actor], self.latest_t[actor] = q, t
        job = self.job
        if job is None or job.actor != actor:
            return
        self._do(job, job.state(q, t, self.pose[actor], time.monotonic()))

    # --- the job's actions ---------------------------------------------------------------
    def _do(self, job: GraspJob, actions: list) -> None:
        for a in actions:
            if isinstance(a, Command):
                self.publish_command(job.actor, a.q, a.t)
            elif isinstance(a, Place):
                self._call_place(job, a.retry)
            elif isinstance(a, Event):
                self._event(job, a)
            elif isinstance(a, Abandon):
                why = a.why
                if a.phase == "place" and not self.place.service_is_ready():
                    service = self.resolve_service_name(self.p.place_object_service)
                    why = f"no {service} service (is arm_sim running?)"
                self.get_logger().warning(
                    ABANDONED.format(seq=job.seq, grasp=job.grasp, actor=job.actor, why=why)
                )
                # every node holding the sequence closes it (no final), clients learn why
                t = max(job.last_t, self.latest_t[job.actor])
                self._event(job, Event("abandoned", t, job.n), reason=why)
                self.count("grasps_abandoned")
        if job.done and self.job is job:
            self.job = None

    def _call_place(self, job: GraspJob, retry: bool) -> None:
        if retry:
            self.count("place_retries")
        if self.future is not None:
            self.place.remove_pending_request(self.future)  # its answer was lost
            self.future = None
        if not self.place.service_is_ready():
            return  # the job asks again after service_retry, and gives up after the timeout
        pl = job.placement
        req = PlaceObject.Request(
            grasp=GRASPS.index(job.grasp),
            actor=ACTORS.index(job.actor),
            perspective=job.perspective if job.actor == "other" else 0,
            yaw=pl.yaw,
        )
        req.position.x, req.position.y = float(pl.xy[0]), float(pl.xy[1])
        req.size = [float(v) for v in pl.size]
        self.future = future = self.place.call_async(req)
        future.add_done_callback(lambda f: self._placed(job, f))

    def _placed(self, job: GraspJob, future) -> None:
        if future is not self.future or future.cancelled():
            return
        self.future = None
        try:
            result = future.result()
        except Exception as exc:  # the service call itself failed
            self._do(job, job.place_failed(f"{self.p.place_object_service} failed: {exc}"))
            return
        if result is None or not result.success:
            message = getattr(result, "message", "no answer")
            self._do(job, job.place_failed(f"the simulator refused the object: {message}"))
            return
        job.placed(stamp_ns(result.sim_time), time.monotonic())

    # --- outputs -------------------------------------------------------------------------
    def publish_command(self, actor: str, q: np.ndarray, t: int) -> None:
        """Targets computed from the state stamped ``t`` (the command carries that stamp)."""
        msg = JointState(name=self.names, position=np.asarray(q, dtype=float).tolist())
        msg.header.stamp = time_msg(t)
        self.pub_cmd[actor].publish(msg)

    def _event(self, job: GraspJob, e: Event, reason: str = "") -> None:
        ev = GraspEvent(
            phase=PHASES[e.phase],
            grasp=GRASPS.index(job.grasp),
            actor=ACTORS.index(job.actor),
            perspective=job.perspective if job.actor == "other" else 0,
            sequence_id=job.seq,
            steps=e.steps,
            success=e.success,
            reason=reason,
        )
        ev.header.stamp = time_msg(e.t)
        ev.header.frame_id = job.actor
        self.pub_event.publish(ev)
        if e.phase == "result":
            self.count("grasps")
            self.count("grasps_successful" if e.success else "grasps_failed")
            where = f" at {job.perspective} deg" if job.actor == "other" else ""
            held = "success" if e.success else "no success"
            self.get_logger().info(
                f"sequence {job.seq}: {job.grasp} by {job.actor}{where}, {job.n} steps, {held}"
            )


def main(args=None) -> int:
    return run(CaclaMotorNode, "cacla_motor", args)


if __name__ == "__main__":
    raise SystemExit(main())
