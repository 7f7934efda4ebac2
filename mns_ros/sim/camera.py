"""The perceptual module (thesis 5.1.1): the 20 keypoints projected onto the right eye,
40 retina values rescaled to [-1, 1], and the perspectives made by turning 3-D
trajectories about the vertical axis through the workspace.

The projection is MuJoCo's own pinhole camera (checked against its renderer): with the
camera position c, its rotation R (columns: image right, image up, backward) and the
vertical field of view fovy,
    p_cam = R^T (p - c),  z = -p_cam.z,  f = (H / 2) / tan(fovy / 2),
    u = W / 2 + f p_cam.x / z,  v = H / 2 - f p_cam.y / z   (pixels, row 0 at the top).
Points outside the picture keep their (extrapolated) coordinates; points behind the eye
are an error.

Retina layout: 40 values (u_0, v_0, u_1, v_1, ...) in keypoint order (the 16 joints in
JOINT_NAMES order, then the thumb, index, middle and ring fingertips). Rescaling to
[-1, 1] is per value over a fixed ``retina_range`` (40 x (lo, hi) pixels), stored with
the dataset so that a live camera node applies the very same map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..body import N_JOINTS
from . import model as mdl
from .tasks import WORKSPACE_CENTRE

N_KEYPOINTS = N_JOINTS + 4
N_RETINA = 2 * N_KEYPOINTS


@dataclass(frozen=True)
class PinholeCamera:
    position: np.ndarray  # (3,) world
    rotation: np.ndarray  # (3, 3) MuJoCo camera frame: x right, y up, z backward
    fovy_deg: float = mdl.FOVY_DEG
    width: int = mdl.IMAGE_W
    height: int = mdl.IMAGE_H

    @classmethod
    def eye(cls) -> PinholeCamera:
        """The scene's right-eye camera, from the same pose the MJCF camera is built from."""
        H = mdl.eye_pose()
        return cls(H[:3, 3].copy(), H[:3, :3] @ np.diag([1.0, -1.0, -1.0]))

    @classmethod
    def from_mujoco(
        cls, model, data, name: str = "eye", width: int = mdl.IMAGE_W, height: int = mdl.IMAGE_H
    ) -> PinholeCamera:
        cid = model.camera(name).id
        return cls(
            data.cam_xpos[cid].copy(),
            data.cam_xmat[cid].reshape(3, 3).copy(),
            float(model.cam_fovy[cid]),
            width,
            height,
        )

    @property
    def focal(self) -> float:
        return 0.5 * self.height / np.tan(np.radians(self.fovy_deg) / 2.0)

    def project(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) world points -> (..., 2) pixel coordinates (u right, v down)."""
        p = (np.asarray(points, dtype=float) - self.position) @ self.rotation
        z = -p[..., 2]
        if (z <= 1e-6).any():
            raise ValueError("a keypoint is at or behind the eye's image plane")
        f = self.focal
        return np.stack(
            [0.5 * self.width + f * p[..., 0] / z, 0.5 * self.height - f * p[..., 1] / z], axis=-1
        )

    def retina(self, keypoints: np.ndarray) -> np.ndarray:
        """(..., 20, 3) keypoints -> (..., 40) pixels, (u, v) interleaved."""
        k = np.asarray(keypoints, dtype=float)
        if k.shape[-2:] != (N_KEYPOINTS, 3):
            raise ValueError(f"keypoints must be (..., {N_KEYPOINTS}, 3), got {k.shape}")
        uv = self.project(k)
        return uv.reshape(uv.shape[:-2] + (N_RETINA,))


def rotate_about_workspace(points: np.ndarray, degrees: float, axis_xy=None) -> np.ndarray:
    """Turn (..., 3) world points by ``degrees`` about the vertical axis through the
    workspace centre (counter-clockwise seen from above): the thesis's way of making the
    90, 180 and 270 deg perspectives from the robot's own (0 deg) trajectories."""

    c = np.array([*(WORKSPACE_CENTRE if axis_xy is None else axis_xy), 0.0])
    a = np.radians(degrees)
    R = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    return (np.asarray(points, dtype=float) - c) @ R.T + c


def retina_range(pixels: np.ndarray, margin: float = 0.05, min_span: float = 4.0) -> np.ndarray:
    """(40, 2) per-value (lo, hi) from (N, 40) pixels: the data's range widened by
    ``margin`` of its span on each side (and to at least ``min_span`` pixels), so that
    new grasps of the same ranges stay inside [-1, 1]."""
    p = np.asarray(pixels, dtype=float).reshape(-1, N_RETINA)
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = np.maximum(hi - lo, min_span)
    mid = 0.5 * (lo + hi)
    half = 0.5 * span * (1.0 + 2.0 * margin)
    return np.stack([mid - half, mid + half], axis=1)
