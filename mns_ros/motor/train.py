"""Train and evaluate the executive module; the model directory layout.

A motor model directory holds ``executive.npz`` (both CACLA networks, kind
``executive_policy``) and ``training.json`` (seed, profile, learning curves, timings),
plus ``training.png`` (the learning curves).
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass

import numpy as np
from tqdm import tqdm

from ..body import GRASPS
from ..files import atomic_write_json
from ..sim import tasks
from ..sim.arm import ArmSim
from . import executive as ex
from . import grasp_training, reach_training
from .episode import run_grasp, start_posture

POLICY_FILE = "executive.npz"
TRAINING_FILE = "training.json"
# Placements for evaluation come from a seed stream training never draws from.
EVAL_SEED_OFFSET = 1_000_003


# The grasp network's learning rule (``Profile.grasp_cacla``, CLI ``--grasp-cacla``):
# - "plain": CACLA exactly as the thesis's Algorithm 1 (the reach network always uses it);
# - "var": CACLA+Var (van Hasselt & Wiering 2007), an improvement beyond the thesis: the
#   actor's step is repeated ceil(delta / std(delta)) times, so one successful lift (a
#   large delta) moves the closure further than a slightly firmer grip. The grasp network
#   makes one decision per episode with a sparse, mostly-binary outcome, where plain CACLA
#   gives a rare success no more weight than a small gain. Measured side by side in
#   docs/BODY.md (seed 1, 50 trials: var 1.00/0.98/1.00, plain 1.00/0.98/0.92 for
#   power/side/precision); both pass the 0.9 floor, var is the default.
CACLA_VARIANTS = ("var", "plain")


@dataclass
class Profile:
    reach_episodes: int = 200_000  # kinematic, 128 in parallel
    grasp_episodes: int = 2400  # physics
    seed: int = 0
    grasp_cacla: str = "var"  # see CACLA_VARIANTS above


def policy_path(directory: str) -> str:
    return os.path.join(directory, POLICY_FILE)


def train(profile: Profile, out_dir: str, progress: bool = True) -> dict:

    os.makedirs(out_dir, exist_ok=True)
    rng = np.random.default_rng(profile.seed)
    if profile.grasp_cacla not in CACLA_VARIANTS:
        raise ValueError(
            f"grasp_cacla must be one of {', '.join(CACLA_VARIANTS)}, got '{profile.grasp_cacla}'"
        )
    reach, grasp = ex.new_networks(profile.seed)
    grasp.variance_scaled = profile.grasp_cacla == "var"
    policy = ex.ExecutivePolicy(reach, grasp)
    t0 = time.perf_counter()
    with tqdm(
        total=profile.reach_episodes,
        desc="reach (kinematic)",
        unit="ep",
        disable=not progress,
        mininterval=1.0,
    ) as bar:
        reach_curve = reach_training.train_reach(reach, profile.reach_episodes, rng, progress=bar)
    t1 = time.perf_counter()
    reach_eval = reach_training.evaluate_reach(
        reach, np.random.default_rng(profile.seed + EVAL_SEED_OFFSET)
    )
    sim = ArmSim()
    with tqdm(
        total=profile.grasp_episodes,
        desc="grasp (physics)",
        unit="ep",
        disable=not progress,
        mininterval=1.0,
    ) as bar:
        grasp_curve = grasp_training.train_grasp(
            sim, policy, profile.grasp_episodes, rng, progress=bar
        )
    t2 = time.perf_counter()
    reach.sigma = grasp.sigma = 0.0
    summary = dict(
        profile=asdict(profile),
        reach_seconds=t1 - t0,
        grasp_seconds=t2 - t1,
        reach_eval_kinematic=reach_eval,
        reach_curve=reach_curve,
        grasp_curve=grasp_curve,
    )
    policy.meta = dict(profile=asdict(profile), trained_by="mns motor train")
    policy.save(policy_path(out_dir))
    atomic_write_json(os.path.join(out_dir, TRAINING_FILE), summary)
    try:
        plot_curves(summary, os.path.join(out_dir, "training.png"))
    except Exception:
        pass
    return summary


def plot_curves(summary: dict, path: str) -> None:
    import matplotlib  # noqa: PLC0415 - pictures only when asked (mns --help imports this)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    rc = summary["reach_curve"]
    a.plot([c["episodes"] for c in rc], [c["pos_err_mm"] for c in rc], label="median error (mm)")
    a.set_yscale("log")
    a.set_xlabel("reach episodes (kinematic)")
    a2 = a.twinx()
    a2.plot(
        [c["episodes"] for c in rc],
        [c["reached"] for c in rc],
        color="C1",
        label="within 4 mm, 3.4 deg",
    )
    a2.set_ylim(0, 1)
    a.set_title("reach network")
    a.legend(loc="upper center", fontsize=8)
    a2.legend(loc="center right", fontsize=8)
    gc = summary["grasp_curve"]
    for g in GRASPS:
        b.plot([c["episodes"] for c in gc], [c[g] for c in gc], label=g)
    b.set_ylim(0, 1.02)
    b.set_xlabel("grasp episodes (physics, exploring)")
    b.set_ylabel("success (last 60 episodes)")
    b.set_title("grasp network")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def load_policy(directory: str) -> ex.ExecutivePolicy:
    path = directory if directory.endswith(".npz") else policy_path(directory)
    return ex.ExecutivePolicy.load(path)


def evaluate(
    policy: ex.ExecutivePolicy,
    trials: int,
    seed: int = 0,
    progress: bool = True,
    sim: ArmSim | None = None,
) -> dict:
    """Deterministic grasps of ``trials`` fresh placements per type (a seed stream apart
    from training's). Success: lifted >= 5 cm and held >= 1 s."""

    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    policy.explore_reach = policy.explore_grasp = False
    rng = np.random.default_rng(seed + EVAL_SEED_OFFSET)
    sim = sim or ArmSim()
    ok = {g: [] for g in GRASPS}
    lengths = {g: [] for g in GRASPS}
    with tqdm(total=trials * len(GRASPS), desc="eval", unit="grasp", disable=not progress) as bar:
        for _ in range(trials):
            for g in GRASPS:
                rec = run_grasp(
                    sim, policy, tasks.sample_placement(g, rng), start=start_posture(rng)
                )
                ok[g].append(rec.success)
                lengths[g].append(len(rec.motor))
                bar.update(1)
    return {
        "success": {g: float(np.mean(v)) for g, v in ok.items()},
        "trials": trials,
        "sequence_length": {
            g: dict(min=int(min(v)), mean=float(np.mean(v)), max=int(max(v)))
            for g, v in lengths.items()
        },
    }
