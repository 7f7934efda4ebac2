"""A tiny trained run for exercising the live graph's plumbing in seconds - the graph
tests and ``mns bench graph`` (when no shipped run exists). NOT a model worth looking at:
the body's scene and camera record 2 grasps per type made by an UNTRAINED executive
policy (fixed seed: the arm moves, it does not grasp), and levels 2-4 train for a few
epochs. Every map, code and net has the thesis's sizes (Table 5.2: F5 12x12, STSp 16x16;
smaller than the quick profile's), so speed and data flow are real.
The policy is stored in the run as executive.npz, which cacla_motor loads."""

from __future__ import annotations

import os

from ..motor.executive import ExecutivePolicy, new_networks
from . import profiles
from .generate import generate
from .train import train_run

TINY = (
    "f5.epochs=30",
    "stsp.epochs=30",
    "bal.nets=2",
    "bal.phase1_epochs=400",
    "bal.phase2_epochs=200",
    "bal.measure_every=100",
    "stsa.epochs=8",
    "split.successful_only=false",
    "f5.rows=12",
    "f5.cols=12",
    "f5.sigma_start=6",
    "stsp.rows=16",
    "stsp.cols=16",
    "stsp.sigma_start=8",
)


def plumbing_run(out: str | os.PathLike, seed: int = 0, instances: int = 2):
    """Make the run in ``out`` (replaced if present); returns its RunDir."""

    policy = ExecutivePolicy(*new_networks(seed))
    ds = generate(policy, instances=instances, seed=seed)
    run = train_run(
        ds,
        out,
        profiles.override(profiles.get("quick"), list(TINY)),
        seed,
        command="mns_ros.pipeline.plumbing.plumbing_run",
        source={"kind": "generated", "policy": f"untrained, seed {seed}"},
        profile="quick",
        force=True,
        progress=False,
        report=False,
    )
    policy.save(str(run.file("executive.npz")))
    return run
