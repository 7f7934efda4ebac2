"""Test grasps kept with their raw retina pixels at several angles (issue 15): the
intermediate angles 45, 135, 225, 315 deg and the frozen test set of pipeline.study. Made
like the dataset (pipeline.generate: the packaged executive policy grasps in MuJoCo, the
self trajectory is turned about the workspace axis and projected onto the eye), but the
pixels are stored raw, so each run maps them with its own retina range. With
``demonstrator=True`` the views are not the turned self trajectory but the demonstrator
arm's own grasp of the instance, standing at each angle in the robot's view
(mns_ros.motor.demonstrator): what the live graph's camera sees."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..body import GRASPS, PERSPECTIVES
from ..data.dataset import to_unit
from ..models.io import load_npz, save_npz
from ..motor.demonstrator import demonstrate
from ..motor.train import load_policy
from ..paths import default_motor_dir
from ..sim import camera as cam
from ..sim import kinematics as kin
from ..sim.arm import ArmSim
from .generate import draws, record_instances
from .inference import Mind, bits, top_k

ALL_ANGLES = (0, 45, 90, 135, 180, 225, 270, 315)
VIEWSET_KIND = "mns_view_set"
VIEWSET_VERSION = 1


def code_readout(mind: Mind, out: np.ndarray, grasp: np.ndarray, motor: np.ndarray):
    """(recognition, overlap) of motor-side outputs ``out`` (P, n_F5): k-WTA with F5's k,
    read like a mirror code; overlap with the instances' own motor codes ``motor`` (P, k)."""
    k = mind.f5.k
    codes = [top_k(o, k) for o in out]
    rec = np.array([mind.readout.from_mirror(c)[0] for c in codes]) == grasp
    ov = np.array([np.intersect1d(c, m).size / k for c, m in zip(codes, motor)])
    return float(rec.mean()), float(ov.mean())


def _demonstrated(policy, records: list, instances: int, seed: int, angles, bar) -> list:
    """Per record, (A, T, 40) retina pixels of the demonstrator grasping the same
    placement from the same start posture at each angle, or None when a demonstration's
    length differs from the robot's own (the record is then kept as unsuccessful)."""
    sim = ArmSim(demonstrator=True)
    eye = cam.PinholeCamera.eye()
    out = []
    try:
        for (_, _, rec), (_, _, _, start) in zip(records, draws(instances, seed)):
            views = []
            for a in angles:
                _, world = demonstrate(sim, policy, rec.placement, a, start=start)
                views.append(eye.retina(world) if len(world) == len(rec.motor) else None)
                bar.update(1)
            out.append(None if any(v is None for v in views) else np.stack(views))
    finally:
        sim.close()
    return out


def record_view_set(
    path: Path,
    instances: int,
    seed: int,
    angles=ALL_ANGLES,
    progress: bool = False,
    demonstrator: bool = False,
) -> Path:
    """Fresh grasps of the robot (``instances`` per type, placement seed ``seed``) by the
    packaged executive policy, kept with their raw retina pixels at ``angles`` (the
    dataset's rotation about the workspace axis, then the eye's projection; or with
    ``demonstrator`` the demonstrator arm's grasp of the same instance there) and their
    motor sequences in [-1, 1] (the joint ranges): a test set mapped by each run's own
    retina range."""
    policy = load_policy(default_motor_dir())
    n = instances * len(GRASPS)
    with tqdm(
        total=n * (1 + len(angles) * demonstrator),
        desc=f"grasps (seed {seed})",
        disable=not progress,
    ) as bar:
        records = record_instances(policy, instances, seed, progress=bar)
        eye = cam.PinholeCamera.eye()
        if demonstrator:
            pixels = _demonstrated(policy, records, instances, seed, angles, bar)
        else:
            pixels = [
                np.stack([eye.retina(cam.rotate_about_workspace(r.keypoints, a)) for a in angles])
                for _, _, r in records
            ]
    motor = [to_unit(r.motor, kin.JOINT_RANGE) for _, _, r in records]
    success = [r.success and p is not None for (_, _, r), p in zip(records, pixels)]
    pixels = [np.zeros((len(angles), len(m), cam.N_RETINA)) if p is None else p
              for p, m in zip(pixels, motor)]  # fmt: skip
    save_npz(
        path,
        VIEWSET_KIND,
        VIEWSET_VERSION,
        {
            "grasp": np.array([GRASPS.index(g) for g, _, _ in records], dtype=np.int64),
            "success": np.array(success),
            "lengths": np.array([len(m) for m in motor], dtype=np.int64),
            "motor": np.concatenate(motor).astype(np.float32),
            "pixels": np.concatenate(pixels, axis=1).astype(np.float32),
            "angles": np.array(angles, dtype=np.int64),
        },
        {
            "seed": int(seed),
            "instances_per_grasp": int(instances),
            "source": "record_view_set",
            "views": "demonstrator" if demonstrator else "rotation",
        },
    )
    return path


@dataclass
class ViewSet:
    """Test grasps with raw retina pixels at several angles (record_view_set)."""

    grasp: np.ndarray
    motor: list
    pixels: list  # each (A, T, 40) raw pixels
    angles: tuple[int, ...]
    meta: dict

    @classmethod
    def load(cls, path) -> ViewSet:
        a, meta, _ = load_npz(
            path,
            VIEWSET_KIND,
            VIEWSET_VERSION,
            required=("grasp", "success", "lengths", "motor", "pixels", "angles"),
        )
        keep = a["success"].astype(bool)
        cut = np.cumsum(a["lengths"])[:-1]
        motor = np.split(a["motor"], cut)
        pixels = np.split(a["pixels"], cut, axis=1)
        return cls(
            a["grasp"][keep],
            [m for m, k in zip(motor, keep) if k],
            [p for p, k in zip(pixels, keep) if k],
            tuple(int(x) for x in a["angles"]),
            meta,
        )

    def evaluate(self, mind: Mind, train_stsp: np.ndarray, train_grasp: np.ndarray) -> dict:
        """Per angle: mirror recognition and overlap, and 1-NN on STSp codes (against the
        train views of the nearest trained perspective)."""
        motor = mind.f5.encode_all(self.motor)
        out: dict = {"mirror": {}, "overlap": {}, "stsp_nn": {}, "n": int(len(self.grasp))}
        for a_i, ang in enumerate(self.angles):
            codes = [mind.stsp.encode(mind.encoding.retina(p[a_i])) for p in self.pixels]
            mirror = np.array([mind.mirror(c)[0] for c in codes])
            rec, ov = code_readout(mind, mirror, self.grasp, motor)
            out["mirror"][str(ang)] = rec
            out["overlap"][str(ang)] = ov
            near = int(np.argmin([abs(((ang - p + 180) % 360) - 180) for p in PERSPECTIVES]))
            T = np.array([bits(c, mind.stsp.n_units) for c in train_stsp[:, near]])
            X = np.array([bits(c, mind.stsp.n_units) for c in codes])
            nn = train_grasp[(X @ T.T).argmax(axis=1)]
            out["stsp_nn"][str(ang)] = float((nn == self.grasp).mean())
        return out
