"""``bal_pf``: the PF pathway, one BAL net between the F5 and STSp codes.

Backward (B: visual -> motor): every STSp code evokes an F5 code, the mirror activity,
on ``f5/mirror`` (with the activity x^B as a picture on ``f5/mirror/activity``). Forward
(F: motor -> visual): every F5 code of the robot's own grasp gives the visual code it
expects to see, on ``stsp/expected``. Both through :class:`~mns_ros.pipeline.inference.Mind`
(BAL then k-WTA with the target map's k), exactly as the offline pipeline computes them.

Without learning the node keeps no state between messages: each output is a function of
one input code, carries its sequence, step, final flag, perspective and stamp, so the node
can be restarted mid-grasp and the graph carries on with the next code. With ``learning``
the net learns from the robot's own grasps
(:class:`~mns_ros.pipeline.development.PathwayLearner`): each own grasp's final F5 code and
its final STSp codes of the four views (``stsp/code``, ``stsp/views``) make its pairs,
learned in the order of the grasps' STARTs once all have come. An own grasp's final
mirror codes (the other views' on ``f5/mirror/views``, for STSa) go out when its turn
comes, just before it is learnt: made by the net as all earlier grasps left it.
"""

from __future__ import annotations

import os

import numpy as np
from mns_msgs.msg import GraspEvent, SparseCode

from ..body import PERSPECTIVES
from ..graph import node
from ..pipeline.development import PathwayLearner, Schedule, fresh
from .assembly import GraspAssembly
from .messages import activity_image, check_event, code_active, make_code
from .node import MnsNode, run
from .run_dir import load_run, loading


class BalPfNode(MnsNode):
    def __init__(self, **kwargs):
        super().__init__(node("bal_pf"), **kwargs)
        rd = load_run(self.p.run_dir)
        with loading():
            self.mind = rd.mind()
        if self.p.learning and self.p.from_scratch:
            self.mind.pf = fresh(self.mind.pf, self.p.seed)
        f5, stsp = self.mind.f5.msom, self.mind.stsp.msom
        self.f5_shape = (f5.rows, f5.cols, self.mind.f5.k)
        self.stsp_shape = (stsp.rows, stsp.cols, self.mind.stsp.k)
        self.mind.mirror(np.arange(self.mind.stsp.k))  # warm up before the first grasp
        self.mind.expected_visual(np.arange(self.mind.f5.k))
        self.pub_mirror = self.publisher("f5/mirror")
        self.pub_views = self.publisher("f5/mirror/views")
        self.pub_expected = self.publisher("stsp/expected")
        self.pub_image = self.publisher("f5/mirror/activity") if self.p.activity_image else None
        self.subscription("stsp/code", self._on_stsp)
        self.subscription("f5/code", self._on_f5)
        self.subscription("stsp/views", lambda m: self._on_stsp(m, views=True))
        self.subscription("mns/grasp_event", self._on_event)
        self.learner = None
        self.assembly = GraspAssembly(
            lambda g: "motor" in g and all(p in g for p in PERSPECTIVES), on_drop=self._flush
        )
        self.deferred: dict[int, list] = {}  # own seq -> its final STSp codes not yet mapped
        if self.p.learning:
            self.learner = PathwayLearner(
                self.mind.pf,
                f5.n_units,
                stsp.n_units,
                Schedule(self.p.develop_grasps),
                self.p.replay,
                self.p.epochs_per_grasp,
                self.p.batch,
            )
            self.timed("warm", self.learner.warm)  # before the first grasp, not during it
        pf = self.mind.pf
        how = (
            f"; learning from {'scratch' if self.p.from_scratch else 'it'}" if self.learner else ""
        )
        self.get_logger().info(f"PF BAL {pf.n_x}-{pf.n_h}-{pf.n_y} from {rd.path}{how}")

    # --- inference -----------------------------------------------------------------------
    def _on_stsp(self, msg: SparseCode, views: bool = False) -> None:
        active = self.parse(code_active, msg, "STSp", *self.stsp_shape)
        if active is None:
            return
        seq = int(msg.sequence_id)
        if self.learner is not None and msg.final and self.assembly.holds(seq):
            # An own grasp's final mirror codes (what STSa learns from) wait for the grasp's
            # turn: made by the net as it stands after every earlier grasp, whenever the
            # views came, so that a replay makes the same codes.
            self.deferred.setdefault(seq, []).append((msg, active, views))
            self._gather(msg, "view", active)
            return
        self._mirror(msg, active, views)
        self._gather(msg, "view", active)

    def _mirror(self, msg: SparseCode, active, views: bool) -> None:
        x_B, mirror = self.mind.mirror(active)
        rows, cols, _ = self.f5_shape
        activations = x_B if self.p.publish_activations else None
        (self.pub_views if views else self.pub_mirror).publish(
            make_code(
                "F5",
                rows,
                cols,
                mirror,
                msg.sequence_id,
                msg.step,
                msg.final,
                msg.header.stamp,
                activations,
                msg.missing_steps,
                msg.perspective,
            )
        )
        if self.pub_image is not None and not views:
            self.pub_image.publish(
                activity_image(x_B, rows, cols, msg.header.stamp, "F5", self.p.image_scale)
            )
        self.count("mirror_codes")

    def _on_f5(self, msg: SparseCode) -> None:
        active = self.parse(code_active, msg, "F5", *self.f5_shape)
        if active is None:
            return
        y_F, expected = self.mind.expected_visual(active)
        rows, cols, _ = self.stsp_shape
        activations = y_F if self.p.publish_activations else None
        self.pub_expected.publish(
            make_code(
                "STSp",
                rows,
                cols,
                expected,
                msg.sequence_id,
                msg.step,
                msg.final,
                msg.header.stamp,
                activations,
                msg.missing_steps,
            )
        )
        self.count("expected_codes")
        self._gather(msg, "motor", active)

    # --- learning ------------------------------------------------------------------------
    def _on_event(self, msg: GraspEvent) -> None:
        if self.learner is None or self.parse(check_event, msg) is None:
            return
        seq = int(msg.sequence_id)
        if msg.phase == GraspEvent.PHASE_START and msg.actor == GraspEvent.ACTOR_SELF:
            self.assembly.start(seq)
        elif msg.phase == GraspEvent.PHASE_ABANDONED:
            self.assembly.abandon(seq)
            self._flush(seq)

    def _gather(self, msg: SparseCode, what: str, active) -> None:
        if self.learner is None or not msg.final:
            return
        key = "motor" if what == "motor" else int(msg.perspective)
        self.assembly.add(int(msg.sequence_id), key, active, spoil=bool(msg.missing_steps))
        for seq, g in self.assembly.ready():
            self._flush(seq)
            self.timed("learn", lambda g=g: self._learn(g))

    def _flush(self, seq: int) -> None:
        """Map and publish the final codes of ``seq`` that waited for its turn."""
        for msg, active, views in self.deferred.pop(seq, []):
            self._mirror(msg, active, views)

    def _learn(self, g: dict) -> None:
        if self.learner.learn(g["motor"], {p: g[p] for p in PERSPECTIVES}):
            self.count("learned_grasps")
        self.count("own_grasps")
        if self.learner.grasps % self.p.checkpoint_every == 0:
            self.checkpoint()

    def checkpoint(self) -> None:
        if not self.p.checkpoint_dir or self.learner is None:
            return
        os.makedirs(self.p.checkpoint_dir, exist_ok=True)
        pf = self.mind.pf
        pf.meta = {
            **pf.meta,
            "k_x": self.mind.f5.k,
            "k_y": self.mind.stsp.k,
            "grasps": self.learner.grasps,
            "selection": "the one net a development learned",
        }
        pf.save(os.path.join(self.p.checkpoint_dir, "pf_bal.npz"))
        self.count("checkpoints")

    def diagnostic_values(self) -> dict[str, str]:
        if self.learner is None:
            return {}
        out = {"learn/grasps": str(self.learner.grasps)}
        out.update({f"learn/{k}": f"{v:.4f}" for k, v in self.learner.recent.items()})
        return out

    def destroy_node(self):
        self.checkpoint()
        return super().destroy_node()


def main(args=None) -> int:
    return run(BalPfNode, "bal_pf", args)


if __name__ == "__main__":
    raise SystemExit(main())
