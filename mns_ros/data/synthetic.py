"""SYNTHETIC grasp-like datasets for tests and for trying the offline pipeline without the
simulator. Nothing here comes from a robot: a toy forward-kinematic arm (a shoulder, an
elbow, a wrist, a thumb and three fingers) moves along hand-written joint trajectories.

What makes them grasp-like, and so a fair workout for levels 2-4 (thesis 5.1.1):
- three grasp types (power, side, precision) share a reach and differ most at the end,
  in wrist orientation and finger closure (the suffix the MSOMs are sensitive to);
- every instance varies: the object's position (reach posture), its size (how far the
  fingers close), the reach/grasp timing, the sequence length (14-26 steps) and a little
  joint noise; so codes are not repetitions of one action plus noise;
- the visual sequences are 20 points (16 joint positions + 4 fingertips) projected by a
  pinhole camera, the other perspectives made as in the thesis: the 3-D trajectory is
  rotated about a vertical axis through the workspace and projected again;
- motor values are rescaled to [-1, 1] by joint ranges, retina values by per-coordinate
  pixel ranges over all perspectives, as the dataset format requires.

The dataset's ``meta["source"]`` is ``"synthetic"``; reports print it.
"""
from __future__ import annotations

import numpy as np

from ..body import GRASPS, N_JOINTS, N_POINTS, PERSPECTIVES
from .dataset import GraspDataset

JOINT_NAMES = (
    "shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup",
    "wrist_pitch", "wrist_yaw", "hand_finger", "thumb_oppose", "thumb_proximal",
    "thumb_distal", "index_proximal", "index_distal", "middle_proximal", "middle_distal",
    "pinky",
)
_DEG = np.pi / 180.0
JOINT_RANGE = np.array([
    (-95.5, 5.0), (0.0, 160.8), (-37.0, 100.0), (5.5, 106.0), (-50.0, 50.0), (-65.0, 10.0),
    (-25.0, 25.0), (0.0, 60.0), (10.0, 90.0), (0.0, 90.0), (0.0, 90.0), (0.0, 90.0),
    (0.0, 90.0), (0.0, 90.0), (0.0, 90.0), (0.0, 115.0)]) * _DEG

_REST = np.array([-10, 15, 0, 20, 0, -10, 0, 10, 20, 5, 5, 5, 5, 5, 5, 5]) * _DEG
_REACH = np.array([-60, 40, 20, 70, 0, -20, 0]) * _DEG          # arm, object at the centre
# Wrist (prosup, pitch, yaw) per grasp type, and the final hand (motors 7-15) for an
# object of nominal size; a bigger object closes the fingers less.
_WRIST = {0: np.array([0, -30, 0]) * _DEG, 1: np.array([-45, -10, 10]) * _DEG,
          2: np.array([20, -50, -10]) * _DEG}
# How each grasp type approaches its object (shoulder pitch, roll, yaw, elbow): a power
# grasp comes from above, a side grasp from the side, a precision grasp low and close.
_APPROACH = {0: np.array([-15, 0, 0, 0]) * _DEG, 1: np.array([0, 15, 20, -10]) * _DEG,
             2: np.array([10, -5, -10, 20]) * _DEG}
_HAND = {0: np.array([15, 60, 40, 60, 70, 70, 70, 70, 100]) * _DEG,     # power: all wrap
         1: np.array([5, 15, 70, 40, 50, 40, 50, 40, 70]) * _DEG,       # side: thumb on index
         2: np.array([30, 75, 45, 35, 45, 30, 25, 20, 110]) * _DEG}     # precision: pinch
_PRESHAPE = np.array([20, 40, 10, 10, 10, 10, 10, 10, 10]) * _DEG
# How the arm posture follows the object's offset (dx, dy, dz) from the centre (rad/m).
_REACH_GAIN = np.array([[-2.0, 0.5, -3.0], [0.5, -2.5, 0.0], [0.0, 2.0, 0.5], [-3.0, 0.0, 2.0],
                        [0.0, 0.3, 0.0], [0.5, 0.0, 1.0], [0.0, 0.8, 0.0]])


def _rot(axis: int, angle: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations about a coordinate axis."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros(angle.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def _chain(p, R, q_axes, links):
    """Walk a chain from (p, R): per joint (axis, angle (T,)) then a link offset (3,).
    Returns the positions after each link and the final frame."""
    out = []
    for (axis, angle), link in zip(q_axes, links):
        R = R @ _rot(axis, angle)
        p = p + np.einsum("tij,j->ti", R, np.asarray(link, float))
        out.append(p)
    return out, p, R


def keypoints(q: np.ndarray) -> np.ndarray:
    """(T, 16) joint angles (radians) -> (T, 20, 3) points in metres (x forward, y left,
    z up): the 16 joint positions in motor order, then the tips of thumb, index, middle
    and ring finger."""
    T = q.shape[0]
    shoulder = np.tile([0.0, -0.11, 0.0], (T, 1))
    R = np.tile(np.eye(3), (T, 1, 1))
    (roll, yaw, elbow), _, R = _chain(shoulder, R, [(1, q[:, 0]), (0, -q[:, 1]), (2, q[:, 2])],
                                      [(0, 0, -0.01), (0, 0, -0.01), (0, 0, -0.13)])
    (prosup,), _, R = _chain(elbow, R, [(1, -q[:, 3])], [(0, 0, -0.14)])
    (pitch, wyaw, palm), _, Rh = _chain(prosup, R, [(2, q[:, 4]), (1, q[:, 5]), (0, q[:, 6])],
                                        [(0, 0, -0.01), (0, 0, -0.01), (0, 0, -0.06)])
    # thumb: opposition turns its plane, proximal and distal bend it
    thumb_base = palm + np.einsum("tij,j->ti", Rh, [0.0, 0.02, 0.01])
    (_, t_prox, t_dist), thumb_tip, _ = _chain(
        thumb_base, Rh, [(2, q[:, 8]), (1, -q[:, 9]), (1, -q[:, 10])],
        [(0.0, 0.0, -0.001), (0.0, 0.0, -0.03), (0.0, 0.0, -0.03)])
    bases, mids, tips = [], [], []
    for k, (prox, dist, off) in enumerate(((q[:, 11], q[:, 12], 0.01), (q[:, 13], q[:, 14], -0.005),
                                           (q[:, 15] * 0.6, q[:, 15] * 0.6, -0.02))):
        base = palm + np.einsum("tij,j->ti", Rh, [0.0, off, -0.01])
        (_, mid, _), tip, _ = _chain(base, Rh, [(0, q[:, 7] * (k - 1) * 0.3), (1, -prox), (1, -dist)],
                                     [(0, 0, -0.002), (0, 0, -0.035), (0, 0, -0.03)])
        bases.append(base)
        mids.append(mid)
        tips.append(tip)
    points = [shoulder, roll, yaw, elbow, prosup, pitch, wyaw, palm, thumb_base, t_prox, t_dist,
              bases[0], mids[0], bases[1], mids[1], bases[2], thumb_tip, *tips]
    return np.stack(points, axis=1)


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s ** 2)


def joint_trajectory(grasp: int, offset: np.ndarray, size: float, steps: int, reach_end: float,
                     rng: np.random.Generator, noise: float = 0.01) -> np.ndarray:
    """(steps, 16) radians: reach from rest to the object (arm), preshape, then close the
    hand to the grasp type's posture scaled by object size (1 = nominal)."""
    t = np.linspace(0.0, 1.0, steps)
    arm_goal = _REACH + _REACH_GAIN @ offset
    arm_goal[:4] += _APPROACH[grasp]
    arm_goal[4:7] += _WRIST[grasp]
    hand_goal = _HAND[grasp] * np.clip(1.25 - 0.25 * size, 0.6, 1.2)
    reach = _min_jerk(t / reach_end)[:, None]
    close = _min_jerk((t - reach_end) / (1.0 - reach_end))[:, None]
    q = np.empty((steps, N_JOINTS))
    q[:, :7] = _REST[:7] + reach * (arm_goal - _REST[:7])
    pre = _REST[7:] + reach * (_PRESHAPE - _REST[7:])
    q[:, 7:] = pre + close * (hand_goal - pre)
    q += rng.normal(0.0, noise, q.shape)
    return np.clip(q, JOINT_RANGE[:, 0], JOINT_RANGE[:, 1])


# Camera behind and above the shoulder looking forward and down at the workspace; the
# other perspectives rotate the scene about the vertical axis through the workspace centre.
_CENTRE = np.array([0.30, -0.05, -0.25])
_CAM = np.array([-0.25, 0.0, 0.30])
_FOCAL, _W, _H = 220.0, 320.0, 240.0


def project(points: np.ndarray, perspective_deg: float) -> np.ndarray:
    """(T, 20, 3) -> (T, 40) pixels (u, v per point) after rotating by the perspective."""
    a = perspective_deg * _DEG
    Rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    p = (points - _CENTRE) @ Rz.T + _CENTRE
    fwd = _CENTRE - _CAM
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    rel = p - _CAM
    depth = np.maximum(rel @ fwd, 0.05)
    u = _W / 2 + _FOCAL * (rel @ right) / depth
    v = _H / 2 - _FOCAL * (rel @ up) / depth
    return np.stack([u, v], axis=-1).reshape(points.shape[0], 2 * N_POINTS)


def synthetic_dataset(n_per_grasp: int = 12, seed: int = 0, steps: tuple[int, int] = (14, 26),
                      noise: float = 0.01, spread: float = 1.0) -> GraspDataset:
    """A SYNTHETIC GraspDataset of ``n_per_grasp`` instances of each grasp type (see the
    module docstring). ``spread`` scales how far object positions and sizes vary between
    instances (1: +-6 cm forward, +-8 cm sideways, +-3 cm up; sizes 0.6-1.4).
    Deterministic for a seed."""
    if int(n_per_grasp) < 1:
        raise ValueError(f"n_per_grasp: expected a positive integer, got {n_per_grasp!r}")
    lo, hi = int(steps[0]), int(steps[1])
    if not 2 <= lo <= hi:
        raise ValueError(f"steps: expected (min, max) with 2 <= min <= max, got {steps!r}")
    rng = np.random.default_rng(seed)
    grasp, instance, motor_rad, pixels = [], [], [], []
    for g in range(len(GRASPS)):
        for i in range(int(n_per_grasp)):
            offset = spread * rng.uniform([-0.06, -0.08, -0.03], [0.06, 0.08, 0.03])
            size = 1.0 + spread * rng.uniform(-0.4, 0.4)
            T = int(rng.integers(lo, hi + 1))
            q = joint_trajectory(g, offset, size, T, rng.uniform(0.5, 0.7), rng, noise)
            pts = keypoints(q)
            grasp.append(g)
            instance.append(i)
            motor_rad.append(q)
            pixels.append(np.stack([project(pts, p) for p in PERSPECTIVES]))
    allpix = np.concatenate([p.reshape(-1, 2 * N_POINTS) for p in pixels])
    lo_px, hi_px = allpix.min(0), allpix.max(0)
    margin = 0.05 * np.maximum(hi_px - lo_px, 1.0)
    retina_range = np.stack([lo_px - margin, hi_px + margin], axis=1)
    span_j = JOINT_RANGE[:, 1] - JOINT_RANGE[:, 0]
    motor = [2.0 * (q - JOINT_RANGE[:, 0]) / span_j - 1.0 for q in motor_rad]
    visual = [2.0 * (p - retina_range[:, 0]) / (retina_range[:, 1] - retina_range[:, 0]) - 1.0
              for p in pixels]
    return GraspDataset(np.array(grasp), np.array(instance), np.ones(len(grasp), bool), motor,
                        visual, JOINT_NAMES, JOINT_RANGE, retina_range,
                        {"source": "synthetic", "generator": "mns_ros.data.synthetic",
                         "seed": int(seed), "n_per_grasp": int(n_per_grasp), "spread": float(spread),
                         "note": "procedural toy arm, not robot data"})


def main(argv=None) -> int:
    """``python -m mns_ros.data.synthetic --out FILE [--per-grasp N] [--seed S] [--spread X]``"""
    import argparse
    p = argparse.ArgumentParser(prog="python -m mns_ros.data.synthetic",
                                description="Write a SYNTHETIC grasp-like GraspDataset (a toy arm, not robot data).")
    p.add_argument("--out", required=True, metavar="FILE")
    p.add_argument("--per-grasp", type=int, default=20, metavar="N", help="instances per grasp type (default 20)")
    p.add_argument("--seed", type=int, default=0, metavar="S")
    p.add_argument("--spread", type=float, default=1.0, metavar="X", help="instance variation scale (default 1)")
    a = p.parse_args(argv)
    try:
        ds = synthetic_dataset(a.per_grasp, a.seed, spread=a.spread)
    except ValueError as exc:
        p.error(str(exc))
    ds.save(a.out)
    print(f"wrote {a.out}: {len(ds)} SYNTHETIC instances, steps {ds.lengths.min()}-{ds.lengths.max()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
