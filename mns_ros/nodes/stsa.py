"""``stsa``: the view-invariant STSa map and the recognition of the seen grasp.

For each step (and the final code) of a seen grasp, the STSp code and the F5 code evoked
from it (``f5/mirror``) of the same sequence, step and final flag are paired
(:class:`~mns_ros.nodes.pairing.CodePairing`); STSa's activity a (eq. 5.1, lateral
weights settled) and its k-WTA code go out on ``stsa/code`` and ``stsa/activity``.
``mns/recognition`` carries the grasp type with per-type scores, read from the mirror code
(source ``mirror``) as soon as it comes and from the STSa code (source ``stsa``), through
the run's :class:`~mns_ros.pipeline.inference.Readout`. An STSa map trained without motor
input takes the STSp code alone.

The recognition names the perspective of the seen sequence, from its GraspEvent START;
codes of a sequence whose START has not come within ``event_wait`` seconds are dropped
(cause ``no_sequence``).
"""

from __future__ import annotations

import os

import numpy as np
from mns_msgs.msg import GraspEvent, Recognition, SparseCode

from ..body import PERSPECTIVES
from ..graph import node
from ..pipeline.development import ReadoutLearner, Schedule, StsaLearner, fresh
from .assembly import GraspAssembly
from .messages import activity_image, check_event, code_active, make_code
from .node import MnsNode, run
from .pairing import CodePairing, Ready
from .run_dir import load_run, loading


class StsaNode(MnsNode):
    def __init__(self, **kwargs):
        super().__init__(node("stsa"), **kwargs)
        rd = load_run(self.p.run_dir)
        with loading():
            self.mind = rd.mind()
        m = self.mind
        self.f5_shape = (m.f5.msom.rows, m.f5.msom.cols, m.f5.k)
        self.stsp_shape = (m.stsp.msom.rows, m.stsp.msom.cols, m.stsp.k)
        self.shape = (m.stsa_map.rows, m.stsa_map.cols)
        uses_motor = m.stsa_uses_motor
        m.stsa(np.arange(m.stsp.k), np.arange(m.f5.k) if uses_motor else None)  # warm up
        self.pairing = CodePairing(
            pairs=uses_motor,
            recognise_mirror=self.p.recognize_from in ("mirror", "both"),
            wait_s=self.p.event_wait,
        )
        self.learner = None
        self.assembly = GraspAssembly(_complete)
        if self.p.learning:
            if self.p.from_scratch:
                m.stsa_map = fresh(m.stsa_map, self.p.seed)
                m.readout = None
            schedule = Schedule(self.p.develop_grasps)
            self.learner = StsaLearner(m.stsa_map, schedule)
            self.timed("warm", self.learner.warm)  # before the first grasp, not during it
            self.readout = ReadoutLearner(m.f5.n_units, m.stsa_map.n_units)
            self.schedule = schedule
        self.pub_code = self.publisher("stsa/code")
        self.pub_image = self.publisher("stsa/activity") if self.p.activity_image else None
        self.pub_recognition = self.publisher("mns/recognition")
        self.subscription("stsp/code", self._on_stsp)
        self.subscription("f5/mirror", self._on_mirror)
        self.subscription("mns/grasp_event", self._on_event)
        self.subscription("f5/code", lambda msg: self._gather(msg, "F5", "motor"))
        self.subscription("stsp/views", lambda msg: self._gather(msg, "STSp", "stsp"))
        self.subscription("f5/mirror/views", lambda msg: self._gather(msg, "F5", "mirror"))
        self.create_timer(0.2, self._expire)
        motor = " + F5 mirror" if uses_motor else " only"
        self.get_logger().info(
            f"STSa {self.shape[0]}x{self.shape[1]} (input: STSp{motor}), from {rd.path}"
        )

    # --- inputs --------------------------------------------------------------------------
    def _on_event(self, msg: GraspEvent) -> None:
        if self.parse(check_event, msg) is None:
            return
        seq = int(msg.sequence_id)
        if msg.phase == GraspEvent.PHASE_START:
            self._do(self.pairing.start(seq, int(msg.perspective)))
            if self.learner is not None and msg.actor == GraspEvent.ACTOR_SELF:
                self.assembly.start(seq, int(msg.grasp))
        elif msg.phase == GraspEvent.PHASE_ABANDONED:
            self.pairing.forget(seq)
            self.assembly.abandon(seq)

    def _on_stsp(self, msg: SparseCode) -> None:
        active = self.parse(code_active, msg, "STSp", *self.stsp_shape)
        if active is not None:
            self._do(self.pairing.stsp(int(msg.sequence_id), int(msg.step), msg.final, active, msg))
            self._learn_from(msg, "stsp", active)

    def _on_mirror(self, msg: SparseCode) -> None:
        active = self.parse(code_active, msg, "F5", *self.f5_shape)
        if active is not None:
            self._do(
                self.pairing.mirror(int(msg.sequence_id), int(msg.step), msg.final, active, msg)
            )
            self._learn_from(msg, "mirror", active)

    # --- learning ------------------------------------------------------------------------
    def _gather(self, msg: SparseCode, area: str, what: str) -> None:
        if self.learner is None or not msg.final:
            return
        shape = self.f5_shape if area == "F5" else self.stsp_shape
        active = self.parse(code_active, msg, area, *shape)
        if active is not None:
            self._learn_from(msg, what, active)

    def _learn_from(self, msg: SparseCode, what: str, active) -> None:
        """A final code of an own grasp: the motor code, or one view's STSp or mirror code."""
        if self.learner is None or not msg.final:
            return
        key = what if what == "motor" else (what, int(msg.perspective))
        self.assembly.add(int(msg.sequence_id), key, active, spoil=bool(msg.missing_steps))
        for _, g in self.assembly.ready():
            self.timed("learn", lambda g=g: self._learn(g))

    def _learn(self, g: dict) -> None:
        m, grasp = self.mind, g["info"]
        views = [(p, g[("stsp", p)], g[("mirror", p)]) for p in PERSPECTIVES]
        n = self.learner.grasps
        if self.schedule.bal_phase(n) > 0 or m.readout is None:  # F5 fixed (or nothing yet)
            self.readout.motor(grasp, g["motor"])
        if self.learner.learn([m.stsa_input(s, mi) for _, s, mi in views]):
            self.count("learned_grasps")
            for p, s, mi in views:
                self.readout.stsa(grasp, p, m.stsa(s, mi)[1])
        readout = self.readout.readout()
        if readout is not None:
            m.set_readout(readout)
        self.count("own_grasps")
        if self.learner.grasps % self.p.checkpoint_every == 0:
            self.checkpoint()

    def checkpoint(self) -> None:
        if not self.p.checkpoint_dir or self.learner is None or self.mind.readout is None:
            return
        os.makedirs(self.p.checkpoint_dir, exist_ok=True)
        m = self.mind
        m.stsa_map.meta = {**m.stsa_map.meta, "grasps": self.learner.grasps}
        m.stsa_map.save(os.path.join(self.p.checkpoint_dir, "stsa_som.npz"))
        m.readout.save(os.path.join(self.p.checkpoint_dir, "readout.npz"))
        self.count("checkpoints")

    def diagnostic_values(self) -> dict[str, str]:
        return {} if self.learner is None else {"learn/grasps": str(self.learner.grasps)}

    def destroy_node(self):
        self.checkpoint()
        return super().destroy_node()

    def _expire(self) -> None:
        for seq, n in self.pairing.expire():
            for _ in range(n):
                self.drop(
                    "no_sequence",
                    f"codes of sequence {seq}, which never started "
                    f"(no GraspEvent START within {self.p.event_wait:g} s)",
                )

    # --- outputs -------------------------------------------------------------------------
    def _do(self, ready: list[Ready]) -> None:
        for r in ready:
            if self.mind.readout is None and r.kind == "mirror":  # a development's first grasps
                self.count("no_readout_yet")
                continue
            if r.kind == "mirror":
                grasp, scores = self.mind.readout.from_mirror(r.mirror)
                self._publish_recognition(Recognition.SOURCE_MIRROR, grasp, scores, r.meta, r.view)
            else:
                self._stsa(r.stsp, r.mirror, r.meta, r.view)

    def _stsa(self, stsp_active, mirror_active, msg: SparseCode, view: int) -> None:
        a, code = self.mind.stsa(stsp_active, mirror_active)
        rows, cols = self.shape
        stamp = msg.header.stamp
        activations = a if self.p.publish_activations else None
        self.pub_code.publish(
            make_code(
                "STSa",
                rows,
                cols,
                code,
                msg.sequence_id,
                msg.step,
                msg.final,
                stamp,
                activations,
                msg.missing_steps,
            )
        )
        if self.pub_image is not None:
            self.pub_image.publish(activity_image(a, rows, cols, stamp, "STSa", self.p.image_scale))
        self.count("stsa_codes")
        if self.p.recognize_from in ("stsa", "both") and self.mind.readout is not None:
            grasp, scores = self.mind.readout.from_stsa(code)
            self._publish_recognition(Recognition.SOURCE_STSA, grasp, scores, msg, view)

    def _publish_recognition(self, source: str, grasp: int, scores, msg: SparseCode, view: int):
        r = Recognition(
            sequence_id=msg.sequence_id,
            step=msg.step,
            final=msg.final,
            perspective=view,
            source=source,
            grasp=int(grasp),
            missing_steps=msg.missing_steps,
        )
        r.scores = np.asarray(scores, dtype=np.float32).tolist()
        r.header.stamp = msg.header.stamp
        r.header.frame_id = source
        self.pub_recognition.publish(r)
        self.count(f"recognitions_{source}")


def _complete(g: dict) -> bool:
    keys = ["motor", *((w, p) for w in ("stsp", "mirror") for p in PERSPECTIVES)]
    return all(k in g for k in keys)


def main(args=None) -> int:
    return run(StsaNode, "stsa", args)


if __name__ == "__main__":
    raise SystemExit(main())
