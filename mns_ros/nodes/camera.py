"""``camera``: the perceptual module (thesis 5.1.1) - the 20 keypoints of the acting arm
projected onto the right-eye retina, 40 values rescaled to [-1, 1], on ``stsp/input``.

Only keypoints within a grasp sequence are sent on (the sequence comes from the grasp
events, by stamp; each message carries its sequence_id and step, so bags of the graph are
training material):
- a grasp of the robot itself (actor SELF): each step in all four perspectives by the
  thesis's method - the 3-D points turned about the vertical axis through the workspace
  by 0, 90, 180 and 270 degrees, then projected;
- a grasp of the demonstrator (actor OTHER): its own keypoints as the eye sees them, in
  the perspective it stands at.
The eye, the workspace axis and the rescaling are those the run's dataset was made with
(``dataset.npz`` metadata and ``encoding.json``), so live input matches training input.
"""

from __future__ import annotations

import numpy as np
from mns_msgs.msg import GraspEvent, Keypoints

from ..body import PERSPECTIVES
from ..graph import node
from ..ros.stamps import stamp_ns, time_msg
from ..sim.camera import PinholeCamera, rotate_about_workspace
from ..sim.tasks import WORKSPACE_CENTRE
from .errors import StartupError
from .gated_stream import GatedStream
from .messages import keypoint_array, keypoints_actor
from .node import MnsNode, run
from .run_dir import load_run, loading


def eye_of(meta: dict):
    """(PinholeCamera, workspace axis (x, y)) the dataset was projected with; the scene's
    eye and workspace centre when the dataset does not say (StartupError if the dataset
    says something else than a pinhole eye)."""
    c = meta.get("camera")
    axis = tuple(meta.get("workspace_axis", WORKSPACE_CENTRE))
    if c is None:
        return PinholeCamera.eye(), axis, "the scene's eye (the dataset names no camera)"
    try:
        cam = PinholeCamera(
            np.asarray(c["position"], float),
            np.asarray(c["rotation"], float),
            float(c["fovy_deg"]),
            int(c["width"]),
            int(c["height"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise StartupError(
            f"the run's dataset names a camera this node cannot use ({exc})"
        ) from None
    return cam, axis, "the dataset's eye"


def retina_views(
    eye, axis, encoding, points: np.ndarray, actor: int, perspective: int
) -> list[tuple[int, np.ndarray]]:
    """[(perspective, 40 retina values in [-1, 1])] of 20 world keypoints: four for the
    robot's own arm (turned about the workspace axis, then projected: thesis 5.1.1), one,
    where it stands, for the demonstrator's. ValueError for a point behind the eye."""
    if actor == Keypoints.ACTOR_SELF:
        views = [(p, rotate_about_workspace(points, p, axis)) for p in PERSPECTIVES]
    else:
        views = [(perspective, points)]
    return [(p, encoding.retina(eye.retina(pts))) for p, pts in views]


class CameraNode(MnsNode):
    def __init__(self, **kwargs):
        super().__init__(node("camera"), **kwargs)
        rd = load_run(self.p.run_dir)
        with loading():
            self.encoding = rd.encoding()
            meta = rd.dataset().meta
        self.eye, self.axis, which = eye_of(meta)
        if meta.get("source") == "synthetic":
            self.get_logger().warning(
                "the run was trained on a SYNTHETIC dataset: its retina is not "
                "this scene's eye, so live input will not look like training input"
            )
        self.pub = self.publisher("stsp/input")
        self.stream = GatedStream(self, self, accepts=_acting)
        self.subscription("arm/keypoints", self._on_keypoints)
        self.get_logger().info(f"projecting onto {which}, rescaled by {rd.file('encoding.json')}")

    def _on_keypoints(self, msg: Keypoints) -> None:
        points = self.parse(keypoint_array, msg)
        actor = None if points is None else self.parse(keypoints_actor, msg)
        if actor is None:
            return
        self.stream.input(stamp_ns(msg.header.stamp), (points, actor, int(msg.perspective)))

    def retina(
        self, points: np.ndarray, actor: int, perspective: int
    ) -> list[tuple[int, np.ndarray]]:
        return retina_views(self.eye, self.axis, self.encoding, points, actor, perspective)

    # --- gate actions --------------------------------------------------------------------
    def on_reset(self, seq: int, event) -> None:
        pass

    def on_step(self, seq: int, step: int, t: int, payload) -> None:
        points, actor, perspective = payload
        try:
            views = self.retina(points, actor, perspective)
        except ValueError as exc:  # a keypoint behind the eye
            self.drop("behind_eye", f"sequence {seq} step {step}: {exc}")
            return
        stamp = time_msg(t)
        for p, r in views:
            out = Keypoints(actor=actor, perspective=p, sequence_id=seq, step=step)
            out.header.stamp = stamp
            out.header.frame_id = "retina"
            out.retina = r.astype(np.float32).tolist()
            self.pub.publish(out)
        self.count("steps")

    def on_final(self, final) -> None:
        pass

    def on_abandon(self, abandoned) -> None:
        pass


def _acting(event: GraspEvent, payload) -> bool:
    """Keypoints of the arm that performs the sequence (the demonstrator's only from
    where the event says it stands)."""
    _, actor, perspective = payload
    return actor == event.actor and (
        actor == Keypoints.ACTOR_SELF or perspective == event.perspective
    )


def main(args=None) -> int:
    return run(CameraNode, "camera", args)


if __name__ == "__main__":
    raise SystemExit(main())
