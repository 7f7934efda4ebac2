"""``arm_sim``: the MuJoCo scene (:class:`mns_ros.sim.arm.ArmSim`, headless) as a node.

One control step = one ``mj_step`` batch of ``substeps`` steps with the commanded targets
held. After each step the node publishes, all stamped with the simulation time:
``/clock`` (rosgraph_msgs/Clock), ``joint_states`` (the robot's 16 motor angles, radians),
``arm/keypoints`` (its 20 keypoints in the world frame, actor SELF), the active object's
pose on ``arm/object_pose``, and with the demonstrator the same for the other agent on
``demonstrator/joint_states``, ``arm/keypoints`` (actor OTHER, with the perspective it
stands at) and ``demonstrator/object_pose``. Position targets come by joint name on
``arm/command`` and ``demonstrator/arm/command``. With ``lockstep`` the scene waits,
during a grasp, for the motor's answer to each state before the next step
(:class:`mns_ros.sim.lockstep.Lockstep`); a grasp's RESULT or ABANDONED ends the wait, as
does ``lockstep_timeout`` without an answer (counted, warned).

Services: ``~/reset`` (std_srvs/Trigger: the scene and the clock back to zero, both arms
at home), ``~/pause`` (std_srvs/SetBool), ``~/step`` (mns_msgs/StepSim, while paused),
``~/place_object`` (mns_msgs/PlaceObject). Time runs at ``real_time_factor`` times wall
time (0: as fast as the machine goes); the achieved factor is on /diagnostics.
"""

from __future__ import annotations

import time
from collections import deque

import mujoco
import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from mns_msgs.msg import GraspEvent, Keypoints
from mns_msgs.srv import PlaceObject, StepSim
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from ..body import ACTORS, GRASPS, HOME
from ..graph import node
from ..ros.stamps import seconds_to_ns, stamp_ns, time_msg
from ..sim.arm import ArmSim
from ..sim.lockstep import Lockstep
from ..sim.tasks import SIZE_RANGES, WORKSPACE_X, WORKSPACE_Y
from .messages import command_targets
from .node import MnsNode, run

TOPIC_PREFIX = {"self": "", "other": "demonstrator/"}
FRAMES = {"self": "world", "other": "demonstrator/base"}  # the actors' root frames
OBJECT_TOPIC = {"self": "arm/object_pose", "other": "demonstrator/object_pose"}
REACH_MARGIN = 0.03  # m beyond the task's placement ranges that is still in reach
MAX_STEPS = 100_000  # per ~/step call


class ArmSimNode(MnsNode):
    def __init__(self, **kwargs):
        super().__init__(node("arm_sim"), **kwargs)
        self.home = HOME
        self.sim = ArmSim(demonstrator=self.p.demonstrator, substeps=self.p.substeps)
        self.sim.reset(HOME)
        self.actors = ACTORS if self.p.demonstrator else ACTORS[:1]
        self.names = list(self.sim.joint_names)
        self.paused = self.p.start_paused
        self.pub_clock = self.publisher("clock")
        self.pub_joints = {a: self.publisher(f"{TOPIC_PREFIX[a]}joint_states") for a in self.actors}
        self.pub_object = {a: self.publisher(OBJECT_TOPIC[a]) for a in self.actors}
        self.pub_keypoints = self.publisher("arm/keypoints")
        for a in self.actors:
            self.subscription(
                f"{TOPIC_PREFIX[a]}arm/command", lambda m, a=a: self._on_command(a, m)
            )
        self.lock = Lockstep() if self.p.lockstep else None
        if self.lock is not None:
            self.subscription("mns/grasp_event", self._on_grasp_event, optional=True)
        self.create_service(Trigger, "~/reset", self._reset)
        self.create_service(SetBool, "~/pause", self._pause)
        self.create_service(StepSim, "~/step", self._step_service)
        self.create_service(PlaceObject, "~/place_object", self._place)
        rtf = self.p.real_time_factor
        self.timer = self.create_timer(self.sim.control_dt / rtf if rtf > 0 else 1e-4, self._tick)
        # while the motor owes an answer the step timer sleeps; this one ends the wait
        self.wait_timer = self.create_timer(self.p.lockstep_timeout, self._waited_too_long)
        self.wait_timer.cancel()
        self._rate = deque(maxlen=50)  # (wall, sim) of recent steps
        self._publish_state()
        self.get_logger().info(
            f"MuJoCo scene{' with the demonstrator' if self.p.demonstrator else ''}, "
            f"control step {self.sim.control_dt * 1000:.0f} ms, real-time factor "
            f"{rtf:g}{' (as fast as possible)' if rtf == 0 else ''}"
            f"{', paused' if self.paused else ''}"
        )

    # --- the loop ------------------------------------------------------------------------
    def _tick(self) -> None:
        if self.paused:
            return
        if self.lock is not None and not self.lock.ready(self._state_ns()):
            self.count("lockstep_waits")
            self.timer.cancel()
            self.wait_timer.reset()
            return
        self._advance()

    def _state_ns(self) -> int:
        return seconds_to_ns(self.sim.time)

    def _resume(self) -> None:
        """Step again once the wait for the motor is over."""
        if self.timer.is_canceled() and self.lock.ready(self._state_ns()):
            self.wait_timer.cancel()
            self.timer.reset()
            if not self.paused:
                self._advance()

    def _waited_too_long(self) -> None:
        self.wait_timer.cancel()
        late = self.lock.give_up(self._state_ns())
        if late:
            self.count("lockstep_timeouts")
            self.get_logger().warning(
                f"no command for {', '.join(late)} within {self.p.lockstep_timeout:g} s "
                f"of the state at {self.sim.time:.2f} s; stepping without it",
                throttle_duration_sec=10.0,
            )
        self.timer.reset()

    def _on_grasp_event(self, msg: GraspEvent) -> None:
        if msg.phase in (GraspEvent.PHASE_RESULT, GraspEvent.PHASE_ABANDONED):
            if msg.actor < len(ACTORS):
                self.lock.release(ACTORS[msg.actor], self._state_ns())
                self._resume()

    def _advance(self) -> None:
        self.sim.step()
        self._rate.append((time.monotonic(), self.sim.time))
        self.count("control_steps")
        self._publish_state()

    def _publish_state(self) -> None:
        stamp = time_msg(seconds_to_ns(self.sim.time))
        self.pub_clock.publish(Clock(clock=stamp))
        for a in self.actors:
            js = JointState(name=self.names, position=self.sim.joint_positions(a).tolist())
            js.header.stamp = stamp
            self.pub_joints[a].publish(js)
            kp = Keypoints(
                actor=ACTORS.index(a),
                perspective=int(round(self.sim.perspective)) if a == "other" else 0,
            )
            kp.header.stamp = stamp
            kp.header.frame_id = "world"
            kp.points = [
                Point(x=float(x), y=float(y), z=float(z)) for x, y, z in self.sim.keypoints(a)
            ]
            self.pub_keypoints.publish(kp)
            if self.sim.active[a] is not None:
                self.pub_object[a].publish(self._object_pose(a, stamp))

    def _object_pose(self, actor: str, stamp) -> PoseStamped:
        p, R = self.sim.object_in_actor_frame(actor)
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
        msg = PoseStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = FRAMES[actor]
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in p)
        (
            msg.pose.orientation.w,
            msg.pose.orientation.x,
            msg.pose.orientation.y,
            msg.pose.orientation.z,
        ) = (float(v) for v in q)
        return msg

    def diagnostic_values(self) -> dict[str, str]:
        out = {"sim_time_s": f"{self.sim.time:.3f}", "paused": str(self.paused).lower()}
        if self.lock is not None:
            out["lockstep/engaged"] = ",".join(sorted(self.lock.engaged)) or "-"
        if len(self._rate) >= 2:
            (w0, s0), (w1, s1) = self._rate[0], self._rate[-1]
            if w1 > w0 and time.monotonic() - w1 < 1.0:
                out["real_time_factor"] = f"{(s1 - s0) / (w1 - w0):.2f}"
        return out

    # --- commands ------------------------------------------------------------------------
    def _on_command(self, actor: str, msg: JointState) -> None:
        q = self.parse(command_targets, msg, self.names, self.sim.targets(actor))
        if q is None:
            return
        self.sim.set_targets(q, actor)
        self.count(f"commands_{actor}")
        if self.lock is not None:
            self.lock.command(actor, stamp_ns(msg.header.stamp))
            self._resume()

    # --- services ------------------------------------------------------------------------
    def _reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.sim.reset(self.home)
        self._rate.clear()
        if self.lock is not None:
            self.lock.reset()
            self._resume()
        self._publish_state()
        self.count("resets")
        response.success, response.message = True, "scene and clock reset to 0; arms at home"
        return response

    def _pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        self.paused = bool(request.data)
        self._rate.clear()
        response.success, response.message = True, "paused" if self.paused else "running"
        return response

    def _step_service(
        self, request: StepSim.Request, response: StepSim.Response
    ) -> StepSim.Response:
        if not self.paused:
            response.success, response.message = (
                False,
                "the simulator is running; pause it first (~/pause true)",
            )
        elif not 1 <= request.steps <= MAX_STEPS:
            response.success, response.message = (
                False,
                f"steps = {request.steps}; allowed 1 .. {MAX_STEPS}",
            )
        else:
            for _ in range(request.steps):
                self._advance()
            response.success, response.message = True, f"{request.steps} control step(s)"
        response.sim_time = time_msg(seconds_to_ns(self.sim.time))
        return response

    def _place(
        self, request: PlaceObject.Request, response: PlaceObject.Response
    ) -> PlaceObject.Response:
        problem = self._check_place(request)
        if problem:
            response.success, response.message = False, problem
            return response
        grasp = GRASPS[request.grasp]
        actor = ACTORS[request.actor]
        size = (
            np.asarray(request.size, dtype=float)
            if len(request.size)
            else np.array([0.5 * (lo + hi) for lo, hi in SIZE_RANGES[grasp]])
        )
        try:
            if actor == "other":
                self.sim.set_perspective(float(request.perspective))
            state = self.sim.place_object(
                grasp,
                (request.position.x, request.position.y),
                size,
                float(request.yaw),
                actor=actor,
            )
        except ValueError as exc:
            response.success, response.message = False, str(exc)
            return response
        self.count("objects_placed")
        response.sim_time = time_msg(seconds_to_ns(self.sim.time))
        response.success = True
        response.message = (
            f"{grasp} object for {actor} at ({state.position[0]:.3f}, {state.position[1]:.3f}, "
            f"{state.position[2]:.3f}) m (world)"
        )
        return response

    def _check_place(self, r: PlaceObject.Request) -> str | None:
        if r.grasp >= len(GRASPS):
            return f"grasp {r.grasp}: expected 0..{len(GRASPS) - 1}"
        if r.actor >= len(ACTORS):
            return f"actor {r.actor}: expected 0 (SELF) or 1 (OTHER)"
        if ACTORS[r.actor] not in self.actors:
            return "this scene has no demonstrator (parameter demonstrator is false)"
        if r.actor == PlaceObject.Request.ACTOR_OTHER and not 0 <= r.perspective < 360:
            return f"perspective {r.perspective}: expected 0..359 deg"
        x, y = r.position.x, r.position.y
        if not (np.isfinite([x, y, r.yaw]).all()):
            return "position and yaw must be finite"
        if not (
            WORKSPACE_X[0] - REACH_MARGIN <= x <= WORKSPACE_X[1] + REACH_MARGIN
            and WORKSPACE_Y[0] - REACH_MARGIN <= y <= WORKSPACE_Y[1] + REACH_MARGIN
        ):
            return (
                f"position ({x:.3f}, {y:.3f}) m is out of the arm's reach: x in "
                f"{WORKSPACE_X[0] - REACH_MARGIN:.2f} .. {WORKSPACE_X[1] + REACH_MARGIN:.2f}, y in "
                f"{WORKSPACE_Y[0] - REACH_MARGIN:.2f} .. {WORKSPACE_Y[1] + REACH_MARGIN:.2f}"
            )
        need = len(SIZE_RANGES[GRASPS[r.grasp]])
        if len(r.size) not in (0, need):
            return f"size of a {GRASPS[r.grasp]} object: {need} values or none, got {len(r.size)}"
        if len(r.size) and not (np.isfinite(r.size).all() and (np.asarray(r.size) > 0).all()):
            return "size values must be positive"
        return None


def main(args=None) -> int:
    return run(ArmSimNode, "arm_sim", args)


if __name__ == "__main__":
    raise SystemExit(main())
