#!/usr/bin/env python3
"""Held-out recognition of a run when each held-out grasp is performed again, from its
recorded start posture and from home.

The dataset's episodes start from a random posture near home (each arm joint within
+-10 deg, mns_ros.motor.episode.start_posture); the posture is replayed from the seed
(mns_ros.pipeline.generate.recorded_starts), and the live demonstrator (mns demo, mns
imitate) starts each held-out grasp there. This performs each held-out instance again
offline at its recorded placement, from that posture and from home, projects it as the
dataset does and reads it through the run's models, beside the dataset's recognition:
from its start it is the recorded grasp again; from home it is another grasp.

    MUJOCO_GL=egl .venv/bin/python scripts/heldout-again.py [RUN_DIR]"""

from __future__ import annotations

import os
import sys

from mns_ros.body import GRASPS, HOME, PERSPECTIVES
from mns_ros.motor.episode import run_grasp
from mns_ros.motor.executive import ExecutivePolicy
from mns_ros.motor.train import POLICY_FILE
from mns_ros.paths import default_motor_dir, shipped_run_dir
from mns_ros.pipeline.generate import perspective_pixels, recorded_starts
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
    starts = recorded_starts(ds.meta)
    wrong = {d: ([], [], []) for d in PERSPECTIVES}  # perspective -> dataset, start, home
    for r in (int(i) for i in test):
        pl = ds.meta["placements"][r]
        placement = tasks.Placement(pl["grasp"], tuple(pl["xy"]), tuple(pl["size"]), pl["yaw"])
        again = [
            mind.encoding.retina(
                perspective_pixels(run_grasp(sim, policy, placement, start=q).keypoints)
            )
            for q in (starts[r], HOME.copy())
        ]
        for p, deg in enumerate(PERSPECTIVES):
            for k, visual in enumerate((ds.visual[r][p], again[0][p], again[1][p])):
                seen = int(mind.observe(visual).grasp_mirror)
                if seen != ds.grasp[r]:
                    wrong[deg][k].append(f"#{r} as {GRASPS[seen]}")
    n = len(test)
    print(f"{rd.path}: {n} held-out instances per perspective, recognition from the mirror code")
    for deg, ways in wrong.items():
        print(
            f"  {deg:>3} deg"
            + "".join(
                f"  {name} {1 - len(w) / n:.2f} ({', '.join(w) or '-'})"
                for name, w in zip(("dataset", "from its start", "from home"), ways)
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
