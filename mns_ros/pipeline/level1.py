"""Level 1 for ``mns train`` without a dataset: the robot learns its three grasps (CACLA
reach and grasp, thesis 5.1.1) and records the motor and visual sequences of grasping.
This calls the body's own motor training and dataset generation - the same code as
``mns motor train`` and ``mns dataset generate`` - and re-implements nothing:

    mns_ros.motor.train.train(Profile(reach_episodes, grasp_episodes, seed), DIR)
    mns_ros.motor.train.load_policy(DIR)
    mns_ros.pipeline.generate.generate(policy, instances, seed)

Everything goes into RUN_DIR/level1/: the motor model (motor/) and the dataset
(dataset.npz), so a run trained from scratch keeps what it was trained on. Parameters:
``level1.instances`` (grasps per type), ``level1.reach_episodes`` and
``level1.grasp_episodes`` (0: the body's defaults).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tqdm import tqdm

from ..body import GRASPS
from ..data.dataset import GraspDataset
from ..files import file_sha256
from ..motor import train as motor_train
from .generate import generate

LEVEL1_DIR = "level1"


def generate_dataset(
    *, out: Path, params: dict[str, Any], seed: int, progress: bool, log: Callable[[str], None]
) -> tuple[GraspDataset, dict[str, Any]]:
    """Train the motor module and generate a grasp dataset into out/level1; returns
    (dataset, source description for run.json)."""
    base = Path(out) / LEVEL1_DIR
    motor_dir = base / "motor"
    defaults = motor_train.Profile()
    profile = motor_train.Profile(
        reach_episodes=params["level1.reach_episodes"] or defaults.reach_episodes,
        grasp_episodes=params["level1.grasp_episodes"] or defaults.grasp_episodes,
        seed=int(seed),
    )
    log(
        f"level 1: motor training ({profile.reach_episodes} reach, {profile.grasp_episodes} grasp "
        f"episodes) into {motor_dir}"
    )
    motor_train.train(profile, str(motor_dir), progress=progress)
    policy = motor_train.load_policy(str(motor_dir))
    n = int(params["level1.instances"])
    log(f"level 1: recording {n} grasps of each type, four perspectives each")
    with tqdm(
        total=n * len(GRASPS), desc="grasps", unit="grasp", disable=not progress, leave=False
    ) as bar:
        ds = generate(
            policy,
            n,
            int(seed),
            progress=bar,
            meta={"model": os.path.abspath(motor_dir), "trained_by": "mns train (level 1)"},
        )
    path = base / "dataset.npz"
    ds.save(str(path))
    return ds, {
        "kind": "level1",
        "path": os.path.abspath(path),
        "sha256": file_sha256(path),
        "motor_model": os.path.abspath(motor_dir),
        "reach_episodes": profile.reach_episodes,
        "grasp_episodes": profile.grasp_episodes,
        "instances_per_grasp": n,
    }
