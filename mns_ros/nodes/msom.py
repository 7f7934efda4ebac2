"""``f5`` and ``stsp`` (and the generic ``msom``): one merge SOM with its k-WTA, area F5
(motor) or STSp (visual).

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
from mns_msgs.msg import GraspEvent, Keypoints
from sensor_msgs.msg import JointState

from ..body import PERSPECTIVES
from ..graph import NodeSpec, node
from ..ros.stamps import stamp_ns, time_msg
from .errors import ParameterError
from .gated_stream import GatedStream
from .messages import activity_image, joint_positions, keypoints_actor, make_code, retina_array
from .node import MnsNode, run
from .run_dir import load_run, loading


class MsomNode(MnsNode):
    def __init__(self, spec: NodeSpec | None = None, **kwargs):
        if spec is None:  # the generic executable: the area parameter says which
            super().__init__(node("f5"), name="msom", **kwargs)
            spec = node("f5" if self.p.area == "F5" else "stsp")
            self.spec = spec
        else:
            super().__init__(spec, **kwargs)
            _check_fixed(spec, self.p)
        self.area = self.p.area
        f5 = self.area == "F5"
        rd = load_run(self.p.run_dir)
        with loading():
            which = 0 if f5 else 1
            self.live = rd.coders()[which]
            self.final = rd.coders()[which]  # its own state: finals never disturb live steps
            self.encoding = rd.encoding()
        self.rows, self.cols = self.live.msom.rows, self.live.msom.cols
        self.final.encode(np.zeros((2, self.final.msom.dim)))  # compile / load the kernels now
        prefix = "f5" if f5 else "stsp"
        self.pub_code = self.publisher(f"{prefix}/code")
        self.pub_image = self.publisher(f"{prefix}/activity") if self.p.activity_image else None
        if f5:
            self.stream = GatedStream(self, self, want=lambda ev: ev.actor == GraspEvent.ACTOR_SELF)
            self.subscription("joint_states", self._on_joints)
        else:
            self.stream = GatedStream(self, self, accepts=self._same_view)
            self.subscription("stsp/input", self._on_retina)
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
        self.stream.input(t, (t, None, None, s, 0))

    def _on_retina(self, msg: Keypoints) -> None:
        r = self.parse(retina_array, msg)
        actor = None if r is None else self.parse(keypoints_actor, msg)
        if actor is None:
            return
        view = int(msg.perspective)
        if actor == Keypoints.ACTOR_SELF and view not in PERSPECTIVES:
            self.drop(
                "wrong_perspective",
                f"a self view at {view} deg: the camera turns the "
                f"robot's own grasps to {PERSPECTIVES} only",
            )
            return
        t = stamp_ns(msg.header.stamp)
        self.stream.input(t, (t, actor, view, r, int(msg.sequence_id)))

    def _same_view(self, event: GraspEvent, payload) -> bool:
        """An input of the sequence: the sequence's actor, seen from where it stands (the
        robot's own grasps: the self view). An input of this very sequence seen from
        elsewhere is counted."""
        _, actor, view, _, seq = payload
        if actor != event.actor:
            return False
        if view == event.perspective:
            return True
        if actor == Keypoints.ACTOR_OTHER and seq == event.sequence_id:
            self.drop(
                "wrong_perspective",
                f"input of sequence {seq} at {view} deg; the "
                f"sequence is seen from {event.perspective} deg",
            )
        return False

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
        last = final.payloads[-1][0]
        self._publish(
            active, self.final.distances, final.seq, final.steps - 1, True, last, final.missing
        )

    def on_abandon(self, abandoned) -> None:
        self.live.reset()

    def _publish(self, active, d, seq, step, final, t, missing: int = 0) -> None:
        stamp = time_msg(t)
        y = np.exp(-d)  # eq. 3.29: y_i = exp(-d_i)
        activations = y if self.p.publish_activations else None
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
                activations,
                missing,
            )
        )
        if self.pub_image is not None:
            self.pub_image.publish(
                activity_image(y, self.rows, self.cols, stamp, self.area, self.p.image_scale)
            )


def _check_fixed(spec: NodeSpec, p) -> None:
    for name, value in spec.fixed.items():
        if getattr(p, name) != value:
            raise ParameterError(
                f"parameter '{name}' = {getattr(p, name)!r}: the {spec.executable} executable "
                f"runs {name} {value!r} (the generic msom executable takes any)"
            )


def main(args=None) -> int:
    return run(lambda: MsomNode(), "msom", args)


def main_f5(args=None) -> int:
    return run(lambda: MsomNode(node("f5")), "f5", args)


def main_stsp(args=None) -> int:
    return run(lambda: MsomNode(node("stsp")), "stsp", args)


if __name__ == "__main__":
    raise SystemExit(main())
