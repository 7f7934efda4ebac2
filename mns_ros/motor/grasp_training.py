"""CACLA training of the grasp network in MuJoCo physics.

Each episode is one grasp of a random placement (types in turn). The arm reaches the
pre-grasp with the trained reach network on the arm's kinematics (as in reach training:
no contact happens before the approach), is put there in the simulator, and from then on
everything is physics: approach, the grasp network's N_CLOSE closure steps (exploring),
the lift, and a 1 s hold.

The grasp network makes one decision per grasp (the closure posture), so an episode is
one transition to a terminal state (gamma plays no part), learned (Algorithm 1) once the
outcome is known. Reward (:func:`grasp_reward`): 1.5 for a success (lifted >= 5 cm, held
>= 1 s); otherwise 0.5 x the grip when the closure ends (ArmSim.grip_force: the smaller of
the thumb + palm and the fingers' normal forces on the object, / 1.5 N, at most 1 --
touch as the skin would feel it; a push from one side earns nothing, and rewarding mere
touch made the thumb alone press the can) + 0.5 x the height reached / 5 cm (clipped to
[0, 1]). Any success outranks any failure.
"""

from __future__ import annotations

import numpy as np

from ..body import GRASPS, HOME
from ..sim import tasks
from ..sim.arm import ArmSim
from . import executive as ex
from .episode import LIFT_MIN, object_info, run_grasp

GRIP_FULL = 1.5  # N of opposed grip force that earns the full grip reward
SUCCESS_REWARD = 1.5


def grasp_reward(success: bool, grip: float, lifted: float) -> float:
    """SUCCESS_REWARD for a success, whatever the grip; otherwise 0.5 x grip (in [0, 1]) +
    0.5 x the height reached / LIFT_MIN (clipped to [0, 1]), at most 1. The grip and
    height only guide the search toward a success: rewarding the grip on successes as
    well pulled the closure toward ever firmer squeezes, which on the card sit right at
    the edge where the index tips it over."""
    if success:
        return SUCCESS_REWARD
    return 0.5 * grip + 0.5 * float(np.clip(lifted / LIFT_MIN, 0.0, 1.0))


def reach_pregrasp_kinematic(
    policy: ex.ExecutivePolicy, obj: ex.ObjectInfo, q0: np.ndarray
) -> np.ndarray:
    """Run the reach phase on the kinematic model (servos assumed to track) and return
    the posture at which the approach would start."""
    policy.begin(obj, q0)
    q = q0.copy()
    while policy.phase == "reach":
        q = policy.step(q)
    return q


def grasp_episode(
    sim: ArmSim,
    policy: ex.ExecutivePolicy,
    placement: tasks.Placement,
    rng: np.random.Generator,
    learn: bool = True,
) -> dict:
    start = HOME.copy()
    start[: ex.N_ARM] += rng.uniform(-np.radians(10), np.radians(10), ex.N_ARM)
    start = np.clip(start, ex.LO, ex.HI)
    # where the reach network would bring the arm (kinematic), then physics from there
    sim.reset(start)
    sim.place_object(placement.grasp, placement.xy, placement.size, placement.yaw)
    q_pre = reach_pregrasp_kinematic(policy, object_info(sim), start)
    contacts: list[np.ndarray] = []
    forces: list[float] = []

    def on_step(phase: str, s: ArmSim) -> None:
        if policy.episode.log[-1][0] in ("grasp", "close"):  # a closure step
            contacts.append(s.contacts())
            forces.append(s.grip_force())

    rec = run_grasp(sim, policy, placement, start=q_pre, reset=True, record=False, on_step=on_step)
    decision = [e for e in policy.episode.log if e[0] == "grasp"]
    if learn and decision:
        _, s, a = decision[0]
        grip = min(forces[-1] / GRIP_FULL, 1.0) if forces else 0.0
        policy.grasp.update(s, a, grasp_reward(rec.success, grip, rec.lifted), s, True)
    return dict(success=rec.success, lifted=rec.lifted, grasp=placement.grasp)


def train_grasp(
    sim: ArmSim,
    policy: ex.ExecutivePolicy,
    episodes: int,
    rng: np.random.Generator,
    sigma: tuple[float, float] = (1.0, 0.05),
    progress=None,
    window: int = 60,
    grasps: tuple[str, ...] = GRASPS,
) -> list[dict]:
    """Train the grasp network for ``episodes`` physics episodes (grasp types in turn)."""
    policy.explore_reach, policy.explore_grasp = False, True
    recent: list[dict] = []
    curve = []
    for i in range(episodes):
        policy.grasp.sigma = sigma[0] * (sigma[1] / sigma[0]) ** (i / max(1, episodes - 1))
        grasp = grasps[i % len(grasps)]
        out = grasp_episode(sim, policy, tasks.sample_placement(grasp, rng), rng)
        recent = (recent + [out])[-window:]
        if i % 30 == 29 or i == episodes - 1:
            rates = {
                g: float(np.mean([o["success"] for o in recent if o["grasp"] == g] or [0.0]))
                for g in grasps
            }
            curve.append(dict(episodes=i + 1, sigma=policy.grasp.sigma, **rates))
            if progress is not None:
                progress.set_postfix({g[:4]: f"{v:.2f}" for g, v in rates.items()})
        if progress is not None:
            progress.update(1)
    policy.explore_grasp = False
    return curve
