"""Generate the grasp dataset (thesis 5.1.1) from the robot's own grasps in MuJoCo.

For each grasp type, N instances: a random placement (position, size, heading within the
ranges of mns_ros.sim.tasks) and a start posture (home +- 10 deg per arm joint), grasped by
the trained executive policy in full physics. Recorded per control step: the 16 measured
joint angles (the motor sequence) and the 20 keypoints. The visual sequences are made as
the thesis made them: the self-observed 3-D trajectory (0 deg) is turned about the
vertical axis through the workspace by 90, 180 and 270 deg and each is projected onto the
right eye (mns_ros.sim.camera). Both are mapped to [-1, 1] by ``to_unit`` (clipped, as the
live nodes map them): motor values per DoF over the joint ranges, retina values per value
over one range fitted to all perspectives of the whole dataset (``retina_range``, kept in
the file for live use).

Every attempt is kept with its success label (lifted >= 5 cm and held >= 1 s).
"""

from __future__ import annotations

import numpy as np

from ..body import GRASPS, JOINT_NAMES, PERSPECTIVES
from ..data.dataset import GraspDataset, to_unit
from ..motor.episode import run_grasp, start_posture
from ..motor.executive import ExecutivePolicy
from ..sim import camera as cam
from ..sim import kinematics as kin
from ..sim import tasks
from ..sim.arm import ArmSim


def draws(instances: int, seed: int):
    """The random draws of a generation: (grasp, i, placement, start posture) for each of
    ``instances`` grasps per type (types interleaved), from ``seed``."""
    rng = np.random.default_rng(seed)
    for i in range(instances):
        for grasp in GRASPS:
            placement = tasks.sample_placement(grasp, rng)
            yield grasp, i, placement, start_posture(rng)


def record_instances(
    policy: ExecutivePolicy, instances: int, seed: int, progress=None, sim: ArmSim | None = None
) -> list:
    """Run ``instances`` grasps per type; returns the GraspRecords (types interleaved)."""
    if instances < 1:
        raise ValueError(f"instances must be >= 1, got {instances}")
    sim = sim or ArmSim()
    records = []
    for grasp, i, placement, start in draws(instances, seed):
        records.append((grasp, i, run_grasp(sim, policy, placement, start=start)))
        if progress is not None:
            progress.update(1)
    return records


def recorded_starts(meta: dict) -> list[np.ndarray | None]:
    """The start posture (16 joint angles) each row of a generated dataset was grasped
    from, or None for a row it cannot be found for (a dataset from elsewhere). The
    postures are not stored: they are replayed from the seed (:func:`draws`), and a row's
    is the one drawn beside its recorded placement (so a dataset of chosen rows, or one
    whose draws no longer replay, still maps right or to None, never to another row's
    posture)."""
    placements = meta.get("placements") or []
    seed, n = meta.get("seed"), meta.get("instances_per_grasp")
    if meta.get("source") != "mns dataset generate" or seed is None or not n:
        return [None] * len(placements)
    # keyed without the yaw: an episode may turn a card's by pi (it looks the same)
    drawn = {(g, *pl.xy, *pl.size): q for g, _, pl, q in draws(int(n), int(seed))}
    return [drawn.get((p["grasp"], *p["xy"], *p["size"])) for p in placements]


def perspective_pixels(
    keypoints: np.ndarray, camera: cam.PinholeCamera | None = None
) -> np.ndarray:
    """(T, 20, 3) self keypoints -> (4, T, 40) retina pixels, PERSPECTIVES order."""
    camera = camera or cam.PinholeCamera.eye()
    return np.stack([camera.retina(cam.rotate_about_workspace(keypoints, p)) for p in PERSPECTIVES])


def build_dataset(records: list, meta: dict) -> GraspDataset:
    joint_range = kin.JOINT_RANGE.copy()
    pixels = [perspective_pixels(rec.keypoints) for _, _, rec in records]
    rr = cam.retina_range(np.concatenate([p.reshape(-1, cam.N_RETINA) for p in pixels]))
    motor = [to_unit(rec.motor, joint_range) for _, _, rec in records]
    visual = [to_unit(p, rr) for p in pixels]
    order = sorted(range(len(records)), key=lambda k: (GRASPS.index(records[k][0]), records[k][1]))
    success = np.array([records[k][2].success for k in order])
    per_grasp = {g: float(np.mean([r.success for gg, _, r in records if gg == g])) for g in GRASPS}
    c = cam.PinholeCamera.eye()
    meta = dict(meta)
    meta.update(
        success_rate=per_grasp,
        control_dt=0.08,
        perspectives="self trajectory turned about the vertical axis through the workspace "
        "centre (counter-clockwise seen from above), then projected (thesis 5.1.1)",
        workspace_axis=list(tasks.WORKSPACE_CENTRE),
        camera=dict(
            position=c.position.tolist(),
            rotation=c.rotation.tolist(),
            fovy_deg=c.fovy_deg,
            width=c.width,
            height=c.height,
        ),
        retina_layout="u0, v0, u1, v1, ... for the 16 joints (joint_names order) then the thumb, "
        "index, middle and ring fingertips; pixels, v down",
        placements=[
            dict(
                grasp=records[k][0],
                xy=list(records[k][2].placement.xy),
                size=list(records[k][2].placement.size),
                yaw=records[k][2].placement.yaw,
            )
            for k in order
        ],
    )
    return GraspDataset(
        grasp=[GRASPS.index(records[k][0]) for k in order],
        instance=[records[k][1] for k in order],
        success=success,
        motor=[motor[k] for k in order],
        visual=[visual[k] for k in order],
        joint_names=JOINT_NAMES,
        joint_range=joint_range,
        retina_range=rr,
        meta=meta,
    )


def generate(
    policy: ExecutivePolicy, instances: int, seed: int, progress=None, meta: dict | None = None
) -> GraspDataset:
    records = record_instances(policy, instances, seed, progress)
    return build_dataset(
        records,
        dict(meta or {}, seed=seed, instances_per_grasp=instances, source="mns dataset generate"),
    )
