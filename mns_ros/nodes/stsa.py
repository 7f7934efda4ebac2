"""``stsa``: the view-invariant STSa map and the recognition of the seen grasp.

For each step (and the final code) of a seen grasp, the STSp code and the F5 code evoked
from it (``f5/mirror``) of the same sequence, step and final flag are paired; STSa's
activity a (eq. 5.1, lateral weights settled) and its k-WTA code go out on ``stsa/code``
and ``stsa/activity``. ``mns/recognition`` carries the grasp type with per-type scores,
read from the mirror code (source ``mirror``) as soon as it comes and from the STSa code
(source ``stsa``), through the run's :class:`~mns_ros.pipeline.inference.Readout`. An
STSa map trained without motor input takes the STSp code alone.

The recognition names the perspective of the seen sequence, from its GraspEvent START;
codes of a sequence whose START has not come within ``event_wait`` seconds are dropped
(cause ``no_sequence``).
"""

from __future__ import annotations

import time
from collections import OrderedDict

import numpy as np
from mns_msgs.msg import GraspEvent, Recognition, SparseCode
from sensor_msgs.msg import Image

from ..ros.qos import EVENTS, IMAGES, STREAM
from ._common import RUN_DIR, activity_params, check_event, loading, run_dir
from .base import MnsNode, Param, run
from .convert import activity_image, code_active, make_code

KEEP = 512  # unpaired codes and known sequences kept (oldest go first)
SOURCES = ("mirror", "stsa", "both")


class StsaNode(MnsNode):
    DEFAULT_NAME = "stsa"
    PARAMS = (
        RUN_DIR,
        Param(
            "recognize_from",
            "both",
            "which codes mns/recognition reads: mirror, stsa or both",
            choices=SOURCES,
        ),
        *activity_params("STSa's activity a", "stsa/activity"),
        Param(
            "event_wait",
            2.0,
            "seconds a code may wait for its sequence's START",
            range=(0.01, 60.0),
        ),
    )

    def __init__(self, name: str | None = None, **kwargs):
        super().__init__(name or self.DEFAULT_NAME, **kwargs)
        rd = run_dir(self)
        with loading():
            self.mind = rd.mind()
        m = self.mind
        self.f5_shape = (m.f5.msom.rows, m.f5.msom.cols, m.f5.k)
        self.stsp_shape = (m.stsp.msom.rows, m.stsp.msom.cols, m.stsp.k)
        self.shape = (m.stsa_map.rows, m.stsa_map.cols)
        self.uses_motor = m.stsa_uses_motor
        m.stsa(np.arange(m.stsp.k), np.arange(m.f5.k) if self.uses_motor else None)  # warm up
        self.views: OrderedDict[int, int] = OrderedDict()  # sequence -> perspective
        self.stsp_codes: OrderedDict[tuple, tuple] = OrderedDict()
        self.mirror_codes: OrderedDict[tuple, tuple] = OrderedDict()
        self.pending: OrderedDict[int, list] = OrderedDict()  # sequence -> [(since, job)]
        self.pub_code = self.create_publisher(SparseCode, "stsa/code", STREAM)
        self.pub_image = (
            self.create_publisher(Image, "stsa/activity", IMAGES) if self.p.activity_image else None
        )
        self.pub_recognition = self.create_publisher(Recognition, "mns/recognition", EVENTS)
        self.create_subscription(SparseCode, "stsp/code", self._on_stsp, STREAM)
        self.create_subscription(SparseCode, "f5/mirror", self._on_mirror, STREAM)
        self.create_subscription(GraspEvent, "mns/grasp_event", self._on_event, EVENTS)
        self.create_timer(0.2, self._evict)
        self.get_logger().info(
            f"STSa {self.shape[0]}x{self.shape[1]} (input: STSp"
            f"{' + F5 mirror' if self.uses_motor else ' only'}), from {rd.path}"
        )

    # --- inputs --------------------------------------------------------------------------
    def _on_event(self, msg: GraspEvent) -> None:
        if self.parse(check_event, msg) is None:
            return
        if msg.phase != GraspEvent.PHASE_START:
            return
        seq = int(msg.sequence_id)
        self.views[seq] = int(msg.perspective)
        _trim(self.views)
        for _, job in self.pending.pop(seq, []):
            job(self.views[seq])

    def _on_stsp(self, msg: SparseCode) -> None:
        active = self.parse(code_active, msg, "STSp", *self.stsp_shape)
        if active is None:
            return
        if not self.uses_motor:
            self._when_known(msg.sequence_id, lambda view: self._stsa(active, None, msg, view))
            return
        key = (msg.sequence_id, msg.step, msg.final)
        mirror = self.mirror_codes.pop(key, None)
        if mirror is None:
            self.stsp_codes[key] = (active, msg)
            _trim(self.stsp_codes)
        else:
            self._when_known(msg.sequence_id, lambda view: self._stsa(active, mirror[0], msg, view))

    def _on_mirror(self, msg: SparseCode) -> None:
        active = self.parse(code_active, msg, "F5", *self.f5_shape)
        if active is None:
            return
        if self.p.recognize_from in ("mirror", "both"):
            self._when_known(
                msg.sequence_id, lambda view: self._recognise_mirror(active, msg, view)
            )
        if not self.uses_motor:
            return
        key = (msg.sequence_id, msg.step, msg.final)
        stsp = self.stsp_codes.pop(key, None)
        if stsp is None:
            self.mirror_codes[key] = (active, msg)
            _trim(self.mirror_codes)
        else:
            self._when_known(
                msg.sequence_id, lambda view: self._stsa(stsp[0], active, stsp[1], view)
            )

    def _when_known(self, seq: int, job) -> None:
        view = self.views.get(int(seq))
        if view is not None:
            job(view)
        else:
            self.pending.setdefault(int(seq), []).append((time.monotonic(), job))
            _trim(self.pending)

    def _evict(self) -> None:
        now = time.monotonic()
        for seq in [s for s, jobs in self.pending.items() if now - jobs[0][0] >= self.p.event_wait]:
            n = len(self.pending.pop(seq))
            for _ in range(n):
                self.drop(
                    "no_sequence",
                    f"codes of sequence {seq}, which never started "
                    f"(no GraspEvent START within {self.p.event_wait:g} s)",
                )

    # --- outputs -------------------------------------------------------------------------
    def _recognise_mirror(self, active, msg: SparseCode, view: int) -> None:
        grasp, scores = self.mind.readout.from_mirror(active)
        self._publish_recognition(Recognition.SOURCE_MIRROR, grasp, scores, msg, view)

    def _stsa(self, stsp_active, mirror_active, msg: SparseCode, view: int) -> None:
        a, code = self.mind.stsa(stsp_active, mirror_active)
        rows, cols = self.shape
        self.pub_code.publish(
            make_code(
                "STSa",
                rows,
                cols,
                code,
                msg.sequence_id,
                msg.step,
                msg.final,
                msg.header.stamp,
                a if self.p.publish_activations else None,
            )
        )
        if self.pub_image is not None:
            self.pub_image.publish(
                activity_image(a, rows, cols, msg.header.stamp, "STSa", self.p.image_scale)
            )
        self.count("stsa_codes")
        if self.p.recognize_from in ("stsa", "both"):
            grasp, scores = self.mind.readout.from_stsa(code)
            self._publish_recognition(Recognition.SOURCE_STSA, grasp, scores, msg, view)

    def _publish_recognition(
        self, source: str, grasp: int, scores, msg: SparseCode, view: int
    ) -> None:
        r = Recognition(
            sequence_id=msg.sequence_id,
            step=msg.step,
            final=msg.final,
            perspective=view,
            source=source,
            grasp=int(grasp),
        )
        r.scores = np.asarray(scores, dtype=np.float32).tolist()
        r.header.stamp = msg.header.stamp
        r.header.frame_id = source
        self.pub_recognition.publish(r)
        self.count(f"recognitions_{source}")


def _trim(d: OrderedDict) -> None:
    while len(d) > KEEP:
        d.popitem(last=False)


def main(args=None) -> int:
    return run(StsaNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
