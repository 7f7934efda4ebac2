"""CACLA training of the grasp network in MuJoCo physics.

Each episode is one grasp of a random placement (types in turn). The arm reaches the
pre-grasp with the trained reach network on the arm's kinematics (as in reach training:
no contact happens before the approach), is put there in the simulator, and from then on
everything is physics: approach, the grasp network's N_CLOSE closure steps (exploring),
the lift, and a 1 s hold.

Reward of closure step k (after the move): 0.05 per hand part (thumb, index, middle,
ring/little, palm) touching the object - 2 per metre the object was pushed sideways
beyond 1 cm. The last closure step is terminal and adds the outcome: 1 for a success
(lifted >= 5 cm, held >= 1 s), otherwise 0.5 x (height reached / 5 cm, clipped to [0, 1]).
gamma = 0.95. The transitions of an episode are learned (Algorithm 1, in order) once its
outcome is known.
"""
from __future__ import annotations

import numpy as np

from ..data.dataset import GRASPS
from ..sim import tasks
from ..sim.arm import ArmSim
from . import executive as ex
from .episode import LIFT_MIN, object_info, run_grasp


def reach_pregrasp_kinematic(policy: ex.ExecutivePolicy, obj: ex.ObjectInfo, q0: np.ndarray) -> np.ndarray:
    """Run the reach phase on the kinematic model (servos assumed to track) and return
    the posture at which the approach would start."""
    policy.begin(obj, q0)
    q = q0.copy()
    while policy.phase == "reach":
        q = policy.step(q)
    return q


def grasp_episode(sim: ArmSim, policy: ex.ExecutivePolicy, placement: tasks.Placement,
                  rng: np.random.Generator, learn: bool = True) -> dict:
    start = ex.HOME.copy()
    start[:ex.N_ARM] += rng.uniform(-np.radians(10), np.radians(10), ex.N_ARM)
    start = np.clip(start, ex.LO, ex.HI)
    # where the reach network would bring the arm (kinematic), then physics from there
    sim.reset(start)
    sim.place_object(placement.grasp, placement.xy, placement.size, placement.yaw)
    q_pre = reach_pregrasp_kinematic(policy, object_info(sim), start)
    rest_xy = sim.object_state().position[:2].copy()
    contacts: list[np.ndarray] = []
    pushed: list[float] = []

    def on_step(phase: str, s: ArmSim) -> None:
        if policy.episode.log[-1][0] == "grasp":       # this step was a closure step
            contacts.append(s.contacts())
            pushed.append(float(np.linalg.norm(s.object_state().position[:2] - rest_xy)))

    rec = run_grasp(sim, policy, placement, start=q_pre, reset=True, record=False, on_step=on_step)
    steps = [e for e in policy.episode.log if e[0] == "grasp"]
    n = len(steps)
    if learn and n:
        S = np.array([e[1] for e in steps])
        A = np.array([e[2] for e in steps])
        r = np.array([0.05 * c.sum() - 2.0 * max(0.0, p - 0.01) for c, p in zip(contacts, pushed)])
        outcome = 1.0 if rec.success else 0.5 * float(np.clip(rec.lifted / LIFT_MIN, 0.0, 1.0))
        r[-1] += outcome
        S_next = np.vstack([S[1:], S[-1:]])
        terminal = np.zeros(n, dtype=bool)
        terminal[-1] = True
        for k in range(n):
            policy.grasp.update(S[k], A[k], r[k], S_next[k], terminal[k])
    return dict(success=rec.success, lifted=rec.lifted, grasp=placement.grasp)


def train_grasp(sim: ArmSim, policy: ex.ExecutivePolicy, episodes: int, rng: np.random.Generator,
                sigma: tuple[float, float] = (0.4, 0.05), progress=None, window: int = 60) -> list[dict]:
    """Train the grasp network for ``episodes`` physics episodes (grasp types in turn)."""
    policy.explore_reach, policy.explore_grasp = False, True
    recent: list[dict] = []
    curve = []
    for i in range(episodes):
        policy.grasp.sigma = sigma[0] * (sigma[1] / sigma[0]) ** (i / max(1, episodes - 1))
        grasp = GRASPS[i % len(GRASPS)]
        out = grasp_episode(sim, policy, tasks.sample_placement(grasp, rng), rng)
        recent = (recent + [out])[-window:]
        if i % 30 == 29 or i == episodes - 1:
            rates = {g: float(np.mean([o["success"] for o in recent if o["grasp"] == g] or [0.0]))
                     for g in GRASPS}
            curve.append(dict(episodes=i + 1, sigma=policy.grasp.sigma, **rates))
            if progress is not None:
                progress.set_postfix({g[:4]: f"{v:.2f}" for g, v in rates.items()})
        if progress is not None:
            progress.update(1)
    policy.explore_grasp = False
    return curve
