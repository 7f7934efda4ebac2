"""The grasp sequence dataset (thesis 5.1.1): per grasp instance, one motor sequence of 16
joint angles and four visual sequences of 40 retina values (one per perspective), with one
row per control step, all rescaled to [-1, 1].

File format (``.npz`` via :mod:`mns_ros.models.io`, kind ``grasp_dataset``, version 1):
``grasp`` (n,) int8 index into GRASPS; ``instance`` (n,) int32; ``success`` (n,) bool;
``lengths`` (n,) int32 steps per sequence; ``motor`` (sum lengths, 16) float32, the
sequences one after another; ``visual`` (4, sum lengths, 40) float32 in PERSPECTIVES order;
``joint_names`` (16,) str; ``joint_range`` (16, 2) radians that map to -1 and 1;
``retina_range`` (40, 2) pixels that map to -1 and 1; metadata as JSON (seed, source...).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterator, Sequence

import numpy as np

from ..body import GRASPS, N_JOINTS, N_RETINA, PERSPECTIVES
from ..models.io import ModelFileError, load_npz, save_npz

KIND = "grasp_dataset"
VERSION = 1


def to_unit(values, ranges) -> np.ndarray:
    """Values (..., n) over per-value ranges (n, 2) to [-1, 1]: ranges[:, 0] -> -1,
    ranges[:, 1] -> 1, clipped, as float32. The one mapping of raw angles and pixels to map
    inputs: the dataset stores exactly these numbers, and the live nodes feed the maps the
    same ones, so a sequence encoded offline and live gives the same code (float64 inputs
    would differ in the last bits and can tip a near-tie in a map's k-WTA)."""
    r = np.asarray(ranges, dtype=np.float64)
    out = 2.0 * (np.asarray(values, dtype=np.float64) - r[:, 0]) / (r[:, 1] - r[:, 0]) - 1.0
    return np.clip(out, -1.0, 1.0).astype(np.float32)


@dataclass
class GraspDataset:
    grasp: np.ndarray                 # (n,) int, index into GRASPS
    instance: np.ndarray              # (n,) int, instance number within its grasp type
    success: np.ndarray               # (n,) bool, the grasp lifted and held its object
    motor: list[np.ndarray]           # n arrays (T_i, 16) in [-1, 1]
    visual: list[np.ndarray]          # n arrays (4, T_i, 40) in [-1, 1], PERSPECTIVES order
    joint_names: tuple[str, ...]
    joint_range: np.ndarray           # (16, 2) radians mapped to -1 and 1
    retina_range: np.ndarray          # (40, 2) pixels mapped to -1 and 1
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.grasp = np.asarray(self.grasp, dtype=np.int8)
        self.instance = np.asarray(self.instance, dtype=np.int32)
        self.success = np.asarray(self.success, dtype=bool)
        self.motor = [np.asarray(m, dtype=np.float32) for m in self.motor]
        self.visual = [np.asarray(v, dtype=np.float32) for v in self.visual]
        self.joint_names = tuple(self.joint_names)
        self.joint_range = np.asarray(self.joint_range, dtype=np.float64)
        self.retina_range = np.asarray(self.retina_range, dtype=np.float64)
        self.validate()

    def __len__(self) -> int:
        return len(self.grasp)

    def validate(self) -> None:
        """Raise ValueError naming the first field that is not as documented."""
        n = len(self.grasp)
        for name in ("instance", "success", "motor", "visual"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"dataset: {name} has {len(getattr(self, name))} entries, grasp has {n}")
        if n and (self.grasp.min() < 0 or self.grasp.max() >= len(GRASPS)):
            raise ValueError(f"dataset: grasp indices must be 0..{len(GRASPS) - 1}")
        for i, (m, v) in enumerate(zip(self.motor, self.visual)):
            if m.ndim != 2 or m.shape[1] != N_JOINTS or m.shape[0] < 1:
                raise ValueError(f"dataset: motor sequence {i} has shape {m.shape}, expected (T, {N_JOINTS})")
            if v.shape != (len(PERSPECTIVES), m.shape[0], N_RETINA):
                raise ValueError(f"dataset: visual sequence {i} has shape {v.shape}, expected "
                                 f"({len(PERSPECTIVES)}, {m.shape[0]}, {N_RETINA})")
            if not (np.isfinite(m).all() and np.isfinite(v).all()):
                raise ValueError(f"dataset: sequence {i} holds NaN or infinite values")
        if len(self.joint_names) != N_JOINTS:
            raise ValueError(f"dataset: {len(self.joint_names)} joint names, expected {N_JOINTS}")
        if self.joint_range.shape != (N_JOINTS, 2) or self.retina_range.shape != (N_RETINA, 2):
            raise ValueError("dataset: joint_range must be (16, 2) and retina_range (40, 2)")

    # --- views -------------------------------------------------------------------------
    @property
    def lengths(self) -> np.ndarray:
        return np.array([len(m) for m in self.motor], dtype=np.int32)

    def visual_sequences(self, indices: Sequence[int] | None = None,
                         perspectives: Sequence[int] = PERSPECTIVES) -> Iterator[tuple[int, int, np.ndarray]]:
        """(instance row, perspective in degrees, (T, 40) sequence) for the chosen rows."""
        rows = range(len(self)) if indices is None else indices
        for i in rows:
            for p in perspectives:
                yield i, p, self.visual[i][PERSPECTIVES.index(p)]

    def subset(self, indices: Sequence[int]) -> "GraspDataset":
        """The rows ``indices``, in that order. Per-instance metadata (``placements``, one
        entry per row) is taken along, so that row i and its placement stay together."""
        idx = [int(i) for i in indices]
        meta = dict(self.meta)
        placements = meta.get("placements")
        if isinstance(placements, list) and len(placements) == len(self):
            meta["placements"] = [placements[i] for i in idx]
        return GraspDataset(self.grasp[idx], self.instance[idx], self.success[idx],
                            [self.motor[i] for i in idx], [self.visual[i] for i in idx],
                            self.joint_names, self.joint_range, self.retina_range, meta)

    def split(self, test_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """Row indices (train, test): per grasp type, a seeded random ``test_fraction`` of
        the instances is held out (at least one when a type has two or more)."""
        if not 0.0 <= test_fraction < 1.0:
            raise ValueError(f"test_fraction must be in [0, 1), got {test_fraction}")
        rng = np.random.default_rng(seed)
        train, test = [], []
        for g in range(len(GRASPS)):
            rows = np.flatnonzero(self.grasp == g)
            rows = rows[rng.permutation(len(rows))]
            n_test = int(round(test_fraction * len(rows)))
            if test_fraction > 0 and len(rows) >= 2:
                n_test = min(max(n_test, 1), len(rows) - 1)
            test.extend(rows[:n_test])
            train.extend(rows[n_test:])
        return np.sort(np.array(train, dtype=int)), np.sort(np.array(test, dtype=int))

    # --- files -------------------------------------------------------------------------
    def save(self, path: str) -> None:
        save_npz(path, KIND, VERSION, {
            "grasp": self.grasp, "instance": self.instance, "success": self.success,
            "lengths": self.lengths,
            "motor": np.concatenate(self.motor) if len(self) else np.zeros((0, N_JOINTS), np.float32),
            "visual": (np.concatenate(self.visual, axis=1) if len(self)
                       else np.zeros((len(PERSPECTIVES), 0, N_RETINA), np.float32)),
            "joint_names": np.array(self.joint_names), "joint_range": self.joint_range,
            "retina_range": self.retina_range,
        }, meta=self.meta)

    @classmethod
    def load(cls, path: str) -> "GraspDataset":
        arrays, meta, _ = load_npz(path, KIND, VERSION, required=(
            "grasp", "instance", "success", "lengths", "motor", "visual", "joint_names",
            "joint_range", "retina_range"))
        lengths = arrays["lengths"].astype(int)
        ends = np.cumsum(lengths)
        if (lengths < 1).any() or arrays["motor"].shape[0] != (ends[-1] if len(ends) else 0):
            raise ModelFileError(f"{path}: sequence lengths do not add up to the stored rows")
        starts = ends - lengths
        try:
            return cls(arrays["grasp"], arrays["instance"], arrays["success"],
                       [arrays["motor"][s:e] for s, e in zip(starts, ends)],
                       [arrays["visual"][:, s:e] for s, e in zip(starts, ends)],
                       tuple(str(j) for j in arrays["joint_names"]), arrays["joint_range"],
                       arrays["retina_range"], meta)
        except ValueError as exc:
            raise ModelFileError(f"{path}: {exc}") from None
