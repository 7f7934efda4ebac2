#!/usr/bin/env python3
"""Which part of a live development holds its held-out recognition back: the maps, BAL or
the read-out. Reads a development run (mns develop --out DEV) and its base run's held-out
instances (30 per view for the shipped run), and prints recognition from the mirror code
per perspective for:

- the run as developed (live maps, live BAL, live read-out);
- the live maps with BAL trained offline on their codes of the same grasps (the quick
  profile's batch schedule, its nets, the best on the train set), read out from all own
  grasps;
- with ``--replay N --per-grasp M``: F5 and STSp learnt online again from the same grasps in
  the same order (mns_ros.pipeline.development.MapLearner, the nodes' seeds), with that
  replay memory, then BAL offline as above; ``--replay 100 --per-grasp 40`` is the nodes'
  default, the baseline for another setting.

    .venv/bin/python scripts/development-parts.py DEV [--seed S] [--replay N --per-grasp M]
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path

import numpy as np

from mns_ros.body import PERSPECTIVES
from mns_ros.pipeline import profiles
from mns_ros.pipeline.development import MapLearner, Schedule, fresh
from mns_ros.pipeline.evaluate import Codes, mirror_measures
from mns_ros.pipeline.inference import AreaCoder, Readout, bits
from mns_ros.pipeline.rundir import RunDir
from mns_ros.pipeline.train import Level2, _seeds, level3


def recognition(mind, base: RunDir) -> str:
    _, test = base.split()
    m = mirror_measures(Codes(mind, base.dataset()), test)
    return "  ".join(f"{d:>3}: {m[str(d)]['recognition']:.3f}" for d in PERSPECTIVES)


def offline_bal(mind, ds, f5, stsp, seed: int):
    """``mind`` with maps ``f5``, ``stsp``, BAL trained offline on their codes of ``ds``
    and the read-out of every own grasp's motor code."""
    motor = f5.encode_all(ds.motor)
    visual = np.array([[stsp.encode(v[p]) for p in range(len(PERSPECTIVES))] for v in ds.visual])
    X = np.array([bits(c, f5.n_units) for c in motor])
    Y = np.array([[bits(c, stsp.n_units) for c in inst] for inst in visual])
    codes = Level2(f5, stsp, {}, motor, visual, X, Y)
    rows, none = np.arange(len(ds)), np.array([], dtype=np.int64)
    bal = level3(codes, ds, rows, none, profiles.get("quick"), _seeds(seed), False,
                 lambda m: None, {})  # fmt: skip
    out = copy.copy(mind)
    out.f5, out.stsp, out.pf = f5, stsp, bal.pf
    r = mind.readout
    out.readout = Readout(X.astype(np.uint8), ds.grasp.astype(np.int64), r.stsa_grasp_hits,
                          r.stsa_perspective_hits)  # fmt: skip
    return out


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dev")
    p.add_argument("--seed", type=int, default=0, help="the offline BAL's seed (default 0)")
    p.add_argument("--replay", type=int)
    p.add_argument("--per-grasp", type=int)
    a = p.parse_args(argv)
    dev = RunDir(a.dev).validate()
    doc = json.loads((Path(a.dev) / "develop.json").read_text())
    base = RunDir(doc["base_run"]).validate()
    mind, ds = dev.mind(), dev.dataset()
    print(f"{a.dev}: held-out recognition from the mirror code ({base.path})")
    print(f"  as developed                        {recognition(mind, base)}")
    print(f"  live maps, BAL offline              "
          f"{recognition(offline_bal(mind, ds, mind.f5, mind.stsp, a.seed), base)}")  # fmt: skip
    if a.replay:
        learning = doc["learning"]
        schedule = Schedule(int(learning["f5"]["develop_grasps"]))
        maps = {}
        for which, coder in zip(("f5", "stsp"), base.coders()):
            s = int(learning[which]["seed"])
            c = AreaCoder(fresh(coder.msom, s), coder.k, coder.area, coder.response)
            maps[which] = MapLearner(c, schedule, a.replay, a.per_grasp, s)
        for i in range(len(ds)):  # the dataset from the bag keeps the grasps' order
            maps["f5"].learn([ds.motor[i]])
            maps["stsp"].learn([ds.visual[i][v] for v in range(len(PERSPECTIVES))])
        again = offline_bal(mind, ds, maps["f5"].coder, maps["stsp"].coder, a.seed)
        print(f"  maps again (replay {a.replay}, {a.per_grasp} a grasp), BAL offline "
              f"{recognition(again, base)}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
