"""``msom``: one merge SOM with its k-WTA, area F5 (motor) or STSp (visual) by parameter.

F5 encodes the robot's own grasps (GraspEvent actor SELF) from ``joint_states``; STSp
encodes every grasp it sees from ``stsp/input``, taking the inputs of the sequence's actor
and perspective (the camera sends all four perspectives of a self grasp). Per input step
the code after that step goes out on ``<area>/code`` (live, evolving activity) with the
map's activity as a picture on ``<area>/activity``; at the grasp's END the sequence code
(thesis 5.1.2: the map's response after the last step) goes out with ``final`` set. Each
message is stamped with the simulation time of the input it comes from.

The final code is computed afresh from exactly the inputs stamped within the sequence
(:class:`~mns_ros.nodes.gate.SequenceGate`), with the same
:class:`~mns_ros.pipeline.inference.AreaCoder` the offline pipeline uses, so it does not
depend on how the topics interleaved on the way here.
"""

from __future__ import annotations

import numpy as np
from mns_msgs.msg import GraspEvent, Keypoints, SparseCode
from sensor_msgs.msg import Image, JointState

from ..ros.qos import EVENTS, IMAGES, STREAM
from ._common import RUN_DIR, GatedStream, activity_params, loading, run_dir, time_msg
from .base import MnsNode, Param, run
from .convert import (
    activity_image,
    joint_positions,
    keypoints_actor,
    make_code,
    retina_array,
    stamp_ns,
)

AREAS = ("F5", "STSp")


class MsomNode(MnsNode):
    DEFAULT_NAME = "msom"
    PARAMS = (
        Param(
            "area",
            "F5",
            "which map: F5 (motor, from joint_states) or STSp (visual, from stsp/input)",
            choices=AREAS,
        ),
        RUN_DIR,
        *activity_params("the map's activity exp(-d)", "<area>/activity"),
        Param(
            "end_timeout",
            3.0,
            "seconds to wait for a sequence's last inputs after its END",
            range=(0.01, 60.0),
        ),
    )

    def __init__(self, name: str | None = None, **kwargs):
        super().__init__(name or self.DEFAULT_NAME, **kwargs)
        self.area = self.p.area
        f5 = self.area == "F5"
        rd = run_dir(self)
        with loading():
            which = 0 if f5 else 1
            self.live = rd.coders()[which]
            self.final = rd.coders()[which]  # its own state: finals never disturb live steps
            self.encoding = rd.encoding()
        self.rows, self.cols = self.live.msom.rows, self.live.msom.cols
        self.final.encode(np.zeros((2, self.final.msom.dim)))  # compile / load the kernels now
        prefix = "f5" if f5 else "stsp"
        self.pub_code = self.create_publisher(SparseCode, f"{prefix}/code", STREAM)
        self.pub_image = (
            self.create_publisher(Image, f"{prefix}/activity", IMAGES)
            if self.p.activity_image
            else None
        )
        if f5:
            self.stream = GatedStream(
                self, self, self.p.end_timeout, want=lambda ev: ev.actor == GraspEvent.ACTOR_SELF
            )
            self.create_subscription(JointState, "joint_states", self._on_joints, STREAM)
        else:
            self.stream = GatedStream(self, self, self.p.end_timeout, accepts=_same_view)
            self.create_subscription(Keypoints, "stsp/input", self._on_retina, STREAM)
        self.create_subscription(GraspEvent, "mns/grasp_event", self.stream.event, EVENTS)
        self.get_logger().info(
            f"{self.area} MSOM {self.rows}x{self.cols}, k = {self.live.k}, from {rd.path}"
        )

    # --- inputs --------------------------------------------------------------------------
    def _on_joints(self, msg: JointState) -> None:
        q = self.parse(joint_positions, msg, self.encoding.joint_names)
        if q is None:
            return
        s = self.encoding.motor(q)
        t = stamp_ns(msg.header.stamp)
        self.stream.input(t, (t, None, None, s))

    def _on_retina(self, msg: Keypoints) -> None:
        r = self.parse(retina_array, msg)
        actor = None if r is None else self.parse(keypoints_actor, msg)
        if actor is None:
            return
        t = stamp_ns(msg.header.stamp)
        self.stream.input(t, (t, actor, int(msg.perspective), r))

    # --- gate actions --------------------------------------------------------------------
    def on_reset(self, seq: int, event) -> None:
        self.live.reset()

    def on_step(self, seq: int, step: int, t: int, payload) -> None:
        active = self.live.step(payload[3])
        self._publish(active, self.live.distances, seq, step, False, t)
        self.count("steps")

    def on_final(self, final) -> None:
        if not final.payloads:
            self.drop(
                "empty_sequence", f"sequence {final.seq} ended with no {self.area} input within it"
            )
            return
        active = self.final.encode(np.array([p[3] for p in final.payloads]))
        # stamped with the last input of the sequence (the END's step)
        self._publish(
            active, self.final.distances, final.seq, final.steps - 1, True, final.payloads[-1][0]
        )

    def _publish(self, active, d, seq, step, final, t) -> None:
        stamp = time_msg(t)
        y = np.exp(-d)  # eq. 3.29: y_i = exp(-d_i)
        self.pub_code.publish(
            make_code(
                self.area,
                self.rows,
                self.cols,
                active,
                seq,
                step,
                final,
                stamp,
                y if self.p.publish_activations else None,
            )
        )
        if self.pub_image is not None:
            self.pub_image.publish(
                activity_image(y, self.rows, self.cols, stamp, self.area, self.p.image_scale)
            )


def _same_view(event: GraspEvent, payload) -> bool:
    _, actor, perspective, _ = payload
    return actor == event.actor and perspective == event.perspective


def main(args=None) -> int:
    return run(MsomNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
