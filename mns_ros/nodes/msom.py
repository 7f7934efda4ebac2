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

With ``learning`` the map learns from every complete own grasp
(:class:`~mns_ros.pipeline.development.MapLearner`): F5 from its motor sequence, STSp from
its four views (STSp then also cuts the three other views of an own grasp and publishes
their final codes on ``stsp/views``, for BAL's phase 2). The grasp's finals are computed
before the map learns from it.
"""

from __future__ import annotations

import os

import numpy as np
from mns_msgs.msg import GraspEvent, Keypoints
from sensor_msgs.msg import JointState

from ..body import PERSPECTIVES
from ..graph import NodeSpec, node
from ..pipeline.development import MapLearner, Schedule, fresh
from ..pipeline.inference import AreaCoder
from ..ros.stamps import stamp_ns, time_msg
from .errors import ParameterError
from .gated_stream import GatedStream
from .messages import activity_image, joint_positions, keypoints_actor, make_code, retina_array
from .node import MnsNode, run
from .run_dir import load_run, loading

SELF = GraspEvent.ACTOR_SELF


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
            self.final = rd.coders()[which]
            self.encoding = rd.encoding()
        if self.p.learning and self.p.from_scratch:
            m = self.final
            self.final = AreaCoder(fresh(m.msom, self.p.seed), m.k, m.area, m.response)
        # its own state (finals never disturb live steps), the same weights
        self.live = AreaCoder(
            _sharing(self.final.msom), self.final.k, self.area, self.final.response
        )
        self.rows, self.cols = self.final.msom.rows, self.final.msom.cols
        self.final.encode(np.zeros((2, self.final.msom.dim)))  # compile / load the kernels now
        prefix = "f5" if f5 else "stsp"
        self.pub_code = self.publisher(f"{prefix}/code")
        self.pub_image = self.publisher(f"{prefix}/activity") if self.p.activity_image else None
        self.pub_views = None if f5 else self.publisher("stsp/views")
        self.learner = None
        if self.p.learning:
            schedule = Schedule(self.p.develop_grasps)
            self.learner = MapLearner(
                self.final, schedule, self.p.replay, self.p.replay_per_grasp, self.p.seed
            )
            self.timed("warm", self.learner.warm)  # before the first grasp, not during it
        self.views: dict[int, dict[int, np.ndarray]] = {}  # own seq -> view -> inputs
        if f5:
            self.stream = GatedStream(self, self, want=lambda ev: ev.actor == SELF)
            self.subscription("joint_states", self._on_joints)
        else:
            self.stream = GatedStream(self, self, accepts=self._same_view)
            if self.learner is not None:  # the other views of the robot's own grasps
                for view in PERSPECTIVES[1:]:
                    GatedStream(
                        self,
                        _View(self, view),
                        want=lambda ev: ev.actor == SELF,
                        accepts=lambda ev, pl, v=view: pl[1] == SELF and pl[2] == v,
                    )
            self.subscription("stsp/input", self._on_retina)
        self.get_logger().info(
            f"{self.area} MSOM {self.rows}x{self.cols}, k = {self.final.k}, from {rd.path}"
            + (
                f"; learning from {'scratch' if self.p.from_scratch else 'it'}"
                if self.learner
                else ""
            )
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
        for stream in self.streams:
            stream.input(t, (t, actor, view, r, int(msg.sequence_id)))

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
        self._publish(
            self.pub_code,
            active,
            self.live.distances,
            seq,
            step,
            False,
            t,
            view=int(payload[2] or 0),
        )
        self.count("steps")

    def on_final(self, final) -> None:
        seqs = self._final(final, self.pub_code)
        if seqs is not None and final.info.actor == SELF and self.learner is not None:
            self._collect(final.seq, int(final.info.perspective), seqs)

    def on_abandon(self, abandoned) -> None:
        self.live.reset()
        self.views.pop(abandoned.seq, None)

    def _final(self, final, pub) -> np.ndarray | None:
        """Publish a sequence's final code on ``pub``; its inputs (T, dim), or None when
        it had none."""
        if not final.payloads:
            self.drop(
                "empty_sequence", f"sequence {final.seq} ended with no {self.area} input within it"
            )
            return None
        seq = np.array([p[3] for p in final.payloads])
        active = self.final.encode(seq)
        # stamped with the last input of the sequence (the END's step)
        last = final.payloads[-1][0]
        view = int(final.payloads[-1][2] or 0)
        self._publish(
            pub,
            active,
            self.final.distances,
            final.seq,
            final.steps - 1,
            True,
            last,
            final.missing,
            view,
        )
        return seq if not final.missing else None

    # --- learning ------------------------------------------------------------------------
    def _collect(self, seq: int, view: int, inputs: np.ndarray) -> None:
        """One view of an own grasp is complete; learn once all of its views are."""
        got = self.views.setdefault(seq, {})
        got[view] = inputs
        want = (0,) if self.area == "F5" else PERSPECTIVES
        if all(v in got for v in want):
            del self.views[seq]
            self.timed("learn", lambda: self._learn([got[v] for v in want]))
        while len(self.views) > 8:  # views of grasps that never completed
            del self.views[min(self.views)]

    def _learn(self, sequences: list[np.ndarray]) -> None:
        if self.learner.learn(sequences):
            self.count("learned_grasps")
        self.count("own_grasps")
        if self.learner.grasps % self.p.checkpoint_every == 0:
            self.checkpoint()

    def checkpoint(self) -> None:
        if not self.p.checkpoint_dir or self.learner is None:
            return
        os.makedirs(self.p.checkpoint_dir, exist_ok=True)
        name = "f5_msom.npz" if self.area == "F5" else "stsp_msom.npz"
        f = self.final
        f.msom.save(
            os.path.join(self.p.checkpoint_dir, name),
            meta={
                "area": self.area,
                "k": f.k,
                "response": f.response,
                "grasps": self.learner.grasps,
            },
        )
        self.count("checkpoints")

    def diagnostic_values(self) -> dict[str, str]:
        if self.learner is None:
            return {}
        out = {"learn/grasps": str(self.learner.grasps), "learn/sigma": f"{self.learner.sigma:.3f}"}
        if self.learner.last_qe is not None:
            out["learn/qe"] = f"{self.learner.last_qe:.4f}"
        return out

    def destroy_node(self):
        self.checkpoint()  # the learned map is kept at shutdown
        return super().destroy_node()

    def _publish(self, pub, active, d, seq, step, final, t, missing: int = 0, view: int = 0):
        stamp = time_msg(t)
        y = np.exp(-d)  # eq. 3.29: y_i = exp(-d_i)
        activations = y if self.p.publish_activations else None
        pub.publish(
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
                view,
            )
        )
        if self.pub_image is not None and pub is self.pub_code:
            self.pub_image.publish(
                activity_image(y, self.rows, self.cols, stamp, self.area, self.p.image_scale)
            )


class _View:
    """The handler of a stream of another view of the robot's own grasps (STSp learning):
    no live codes; the final goes out on stsp/views and joins the grasp's views."""

    def __init__(self, node: MsomNode, view: int):
        self.node, self.view = node, view

    def on_reset(self, seq, event) -> None:
        pass

    def on_step(self, seq, step, t, payload) -> None:
        pass

    def on_final(self, final) -> None:
        seqs = self.node._final(final, self.node.pub_views)
        if seqs is not None:
            self.node._collect(final.seq, self.view, seqs)

    def on_abandon(self, abandoned) -> None:
        self.node.views.pop(abandoned.seq, None)


def _sharing(msom):
    """An MSOM object of its own (its own context state) over the same weight arrays."""
    twin = type(msom).__new__(type(msom))
    twin.__dict__.update(msom.__dict__)
    twin._d = np.empty_like(msom._d)
    twin._prev = -1
    return twin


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
