"""``bal_pf``: the PF pathway, one trained BAL net between the F5 and STSp codes.

Backward (B: visual -> motor): every STSp code evokes an F5 code, the mirror activity,
on ``f5/mirror`` (with the activity x^B as a picture on ``f5/mirror/activity``). Forward
(F: motor -> visual): every F5 code of the robot's own grasp gives the visual code it
expects to see, on ``stsp/expected``. Both through :class:`~mns_ros.pipeline.inference.Mind`
(BAL then k-WTA with the target map's k), exactly as the offline pipeline computes them.

The node keeps no state between messages: each output is a function of one input code,
carries its sequence, step, final flag and stamp, so the node can be restarted mid-grasp
and the graph carries on with the next code.
"""

from __future__ import annotations

import numpy as np
from mns_msgs.msg import SparseCode

from ..graph import node
from .messages import activity_image, code_active, make_code
from .node import MnsNode, run
from .run_dir import load_run, loading


class BalPfNode(MnsNode):
    def __init__(self, **kwargs):
        super().__init__(node("bal_pf"), **kwargs)
        rd = load_run(self.p.run_dir)
        with loading():
            self.mind = rd.mind()
        f5, stsp = self.mind.f5.msom, self.mind.stsp.msom
        self.f5_shape = (f5.rows, f5.cols, self.mind.f5.k)
        self.stsp_shape = (stsp.rows, stsp.cols, self.mind.stsp.k)
        self.mind.mirror(np.arange(self.mind.stsp.k))  # warm up before the first grasp
        self.mind.expected_visual(np.arange(self.mind.f5.k))
        self.pub_mirror = self.publisher("f5/mirror")
        self.pub_expected = self.publisher("stsp/expected")
        self.pub_image = self.publisher("f5/mirror/activity") if self.p.activity_image else None
        self.subscription("stsp/code", self._on_stsp)
        self.subscription("f5/code", self._on_f5)
        pf = self.mind.pf
        self.get_logger().info(f"PF BAL {pf.n_x}-{pf.n_h}-{pf.n_y} from {rd.path}")

    def _on_stsp(self, msg: SparseCode) -> None:
        active = self.parse(code_active, msg, "STSp", *self.stsp_shape)
        if active is None:
            return
        x_B, mirror = self.mind.mirror(active)
        rows, cols, _ = self.f5_shape
        self.pub_mirror.publish(
            make_code(
                "F5",
                rows,
                cols,
                mirror,
                msg.sequence_id,
                msg.step,
                msg.final,
                msg.header.stamp,
                x_B if self.p.publish_activations else None,
                msg.missing_steps,
            )
        )
        if self.pub_image is not None:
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
                y_F if self.p.publish_activations else None,
                msg.missing_steps,
            )
        )
        self.count("expected_codes")


def main(args=None) -> int:
    return run(BalPfNode, "bal_pf", args)


if __name__ == "__main__":
    raise SystemExit(main())
