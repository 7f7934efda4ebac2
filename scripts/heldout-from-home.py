#!/usr/bin/env python3
"""Held-out recognition of a run when each held-out grasp is performed again from home.

The dataset's episodes start from a random posture near home (each arm joint within
+-10 deg, mns_ros.motor.episode.start_posture), and the posture is not kept; the live
graph's demonstrator (mns demo, mns imitate) starts every grasp from home. This performs
each held-out instance again offline, at its recorded placement but from home, projects
it as the dataset does and reads it through the run's models: the recognition the live
demonstrator should give, beside the dataset's.

    MUJOCO_GL=egl .venv/bin/python scripts/heldout-from-home.py [RUN_DIR]"""

from __future__ import annotations

import os
import sys

from mns_ros.body import GRASPS, HOME, PERSPECTIVES
from mns_ros.motor.episode import run_grasp
from mns_ros.motor.executive import ExecutivePolicy
from mns_ros.motor.train import POLICY_FILE
from mns_ros.paths import default_motor_dir, shipped_run_dir
from mns_ros.pipeline.generate import perspective_pixels
from mns_ros.pipeline.rundir import RunDir
from mns_ros.sim import tasks
from mns_ros.sim.arm import ArmSim


def main(argv: list[str]) -> int:
    rd = RunDir(argv[0] if argv else shipped_run_dir()).validate()
    mind, ds = rd.mind(), rd.dataset()
    _, test = rd.split()
    policy = ExecutivePolicy.load(os.path.join(default_motor_dir(), POLICY_FILE))
    policy.explore_reach = policy.explore_grasp = False
    sim = ArmSim()
    wrong = {d: ([], []) for d in PERSPECTIVES}  # perspective -> (dataset, from home)
    for r in (int(i) for i in test):
        pl = ds.meta["placements"][r]
        placement = tasks.Placement(pl["grasp"], tuple(pl["xy"]), tuple(pl["size"]), pl["yaw"])
        home = mind.encoding.retina(
            perspective_pixels(run_grasp(sim, policy, placement, start=HOME.copy()).keypoints)
        )
        for p, deg in enumerate(PERSPECTIVES):
            for k, visual in enumerate((ds.visual[r][p], home[p])):
                seen = int(mind.observe(visual).grasp_mirror)
                if seen != ds.grasp[r]:
                    wrong[deg][k].append(f"#{r} as {GRASPS[seen]}")
    n = len(test)
    print(f"{rd.path}: {n} held-out instances per perspective, recognition from the mirror code")
    for deg, (dataset, home) in wrong.items():
        print(
            f"  {deg:>3} deg  dataset {1 - len(dataset) / n:.2f} ({', '.join(dataset) or '-'})"
            f"  from home {1 - len(home) / n:.2f} ({', '.join(home) or '-'})"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
