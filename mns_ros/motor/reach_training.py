"""CACLA training of the reach network on the arm's kinematics, many episodes at once.

The arm is servo-controlled with gravity compensation and its servos settle within one
80 ms control step (measured: < 0.01 mm of hand error after a 5 deg step, see
docs/BODY.md), so during reaching -- before the hand touches anything -- the next posture
is the commanded one. Reach episodes therefore run on the arm's forward kinematics
(mns_ros.sim.kinematics: the same DH chain the MJCF arm is built from, matched to MuJoCo
within 3 micrometres by test_sim_kinematics), B episodes in parallel, with the CACLA
updates of Algorithm 1 for each transition. Contact with objects is left to the physics
stage (grasp training and evaluation run the whole sequence in MuJoCo).

Episode: a random grasp type and placement (mns_ros.sim.tasks), the arm at home with up
to +-10 deg of noise per joint, then the reach phases of the sequence -- pre-grasp,
grasp, and the rising lift targets -- switched exactly as the executive switches them.

Reward per step (the progress the move made, gamma = 0):

    r = d_before - d_after - 1 [low]
    d = log(1 + |e_p| / 5 mm) + log(1 + |e_r| / 0.05 rad)

with e_p, e_r the hand's position and rotation error against the current target
(logarithmic: closing the last millimetres pays as much as the first centimetres), and
low = some hand keypoint, with the hand in its pre-shape, below the table top + 12 mm.
``REWARD_MODE = distance_reward`` (r = -0.1 d_after - 1 [low]) is the alternative that
was measured against it and learned worse (docs/BODY.md).
"""

from __future__ import annotations

import numpy as np

from ..body import GRASPS, HOME
from ..models.cacla import CACLA
from ..sim import kinematics as kin
from ..sim import model as mdl
from ..sim import tasks
from . import executive as ex

START_NOISE = np.radians(10.0)
TABLE_CLEARANCE = 0.012
CLOSE = (0.004, 0.06)
REACH_PHASES = ("reach", "approach", "lift")


def _sample_targets(rng: np.random.Generator, n: int):
    g = rng.integers(0, len(GRASPS), n)
    P = np.empty((3, n, 3))
    R = np.empty((3, n, 3, 3))
    point = np.empty((n, 3))
    pre = np.empty((n, ex.N_HAND))
    for i in range(n):
        grasp = GRASPS[g[i]]
        pl = tasks.sample_placement(grasp, rng)
        T = tasks.grasp_targets(grasp, pl.position, pl.size, pl.yaw)
        for j, name in enumerate(("pregrasp", "grasp", "lift")):
            P[j, i], R[j, i] = T[name].position, T[name].rotation
        point[i] = T["grasp"].point
        pre[i] = tasks.preshape(grasp)
    return g, P, R, point, pre


def distance(e_p: np.ndarray, e_r: np.ndarray) -> np.ndarray:
    """Logarithmic pose distance: the last millimetres count as much as the first
    centimetres."""
    return np.log1p(np.linalg.norm(e_p, axis=-1) / 0.005) + np.log1p(
        np.linalg.norm(e_r, axis=-1) / 0.05
    )


def _reward(
    d_before: np.ndarray, e_p: np.ndarray, e_r: np.ndarray, q_arm: np.ndarray, pre: np.ndarray
) -> np.ndarray:
    # keypoints are capsule axes; the finger surfaces lie up to 7.5 mm further out
    low = (
        kin.keypoints(np.concatenate([q_arm, pre], axis=-1))[..., 2].min(axis=-1)
        < mdl.TABLE_TOP + TABLE_CLEARANCE
    )
    return REWARD_MODE(d_before, distance(e_p, e_r)) - 1.0 * low


def progress_reward(d_before, d_after):
    return d_before - d_after


def distance_reward(d_before, d_after):
    return -0.1 * d_after


REWARD_MODE = progress_reward


def run_batch(net: CACLA, rng: np.random.Generator, n: int, learn: bool, explore: bool):
    """Run n parallel reach episodes; returns per-episode final (position, angle) errors
    at the grasp target (end of the approach phase) and the mean reward."""
    g, P, R, point, pre = _sample_targets(rng, n)
    q = np.clip(
        HOME[: ex.N_ARM] + rng.uniform(-START_NOISE, START_NOISE, (n, ex.N_ARM)),
        ex.LO[: ex.N_ARM],
        ex.HI[: ex.N_ARM],
    )
    phase = np.zeros(n, dtype=int)  # index into REACH_PHASES; 3 = finished
    k = np.zeros(n, dtype=int)
    grasp_err = np.full((n, 2), np.inf)
    budget = np.array([ex.BUDGET[p] for p in REACH_PHASES])
    tol = np.array([ex.TOLERANCE[p] for p in REACH_PHASES])
    rewards = []
    rows = np.arange(n)
    while (phase < 3).any():
        live = phase < 3
        i = rows[live]
        ph = phase[i]
        Pt = P[ph, i]
        lifting = ph == 2  # the lift target rises LIFT_RATE per step from the grasp pose
        Pt[lifting, 2] = P[1, i[lifting], 2] + np.minimum(
            tasks.LIFT, ex.LIFT_RATE * (k[i[lifting]] + 1)
        )
        s, e_p0, e_r0 = ex.reach_state(q[i], g[i], point[i], Pt, R[ph, i])
        a = net.act(s, explore=explore)  # the executed action, within [-1, 1]
        step = ex.reach_step(e_p0, e_r0, ph == 1)[:, None]
        q2 = np.clip(q[i] + step * a, ex.LO[: ex.N_ARM], ex.HI[: ex.N_ARM])
        s2, e_p, e_r = ex.reach_state(q2, g[i], point[i], Pt, R[ph, i])
        r = _reward(distance(e_p0, e_r0), e_p, e_r, q2, pre[i])
        if learn:
            net.update(s, a, r, s2, False)
        rewards.append(r.mean())
        q[i] = q2
        k[i] += 1
        dp, dr = np.linalg.norm(e_p, axis=-1), np.linalg.norm(e_r, axis=-1)
        e_fp, e_fr = kin.pose_error(q2, point[i], P[ph, i], R[ph, i])  # against the final target
        reached = (np.linalg.norm(e_fp, axis=-1) < tol[ph, 0]) & (
            np.linalg.norm(e_fr, axis=-1) < tol[ph, 1]
        )
        reached &= ~((ph == 0) & (k[i] < ex.PRESHAPE_STEPS))
        switch = reached | (k[i] >= budget[ph])
        at_grasp = switch & (ph == 1)
        grasp_err[i[at_grasp]] = np.stack([dp, dr], axis=-1)[at_grasp]
        phase[i[switch]] += 1
        k[i[switch]] = 0
    return grasp_err, float(np.mean(rewards))


def train_reach(
    net: CACLA,
    episodes: int,
    rng: np.random.Generator,
    batch: int = 128,
    sigma: tuple[float, float] = (0.3, 0.02),
    progress=None,
) -> list[dict]:
    """Train ``net`` on ``episodes`` kinematic reach episodes. Exploration sigma falls
    geometrically from sigma[0] to sigma[1]. Returns a learning curve."""
    n_iter = max(1, int(np.ceil(episodes / batch)))
    curve = []
    for it in range(n_iter):
        net.sigma = sigma[0] * (sigma[1] / sigma[0]) ** (it / max(1, n_iter - 1))
        err, mean_r = run_batch(net, rng, batch, learn=True, explore=True)
        if it % 10 == 0 or it == n_iter - 1:
            ok = (err[:, 0] < CLOSE[0]) & (err[:, 1] < CLOSE[1])
            curve.append(
                dict(
                    episodes=(it + 1) * batch,
                    sigma=net.sigma,
                    reward=mean_r,
                    reached=float(ok.mean()),
                    pos_err_mm=float(np.median(err[:, 0]) * 1000),
                )
            )
        if progress is not None:
            progress.update(batch)
            if curve:
                progress.set_postfix(
                    reached=f"{curve[-1]['reached']:.2f}", err_mm=f"{curve[-1]['pos_err_mm']:.1f}"
                )
    return curve


def evaluate_reach(net: CACLA, rng: np.random.Generator, n: int = 512) -> dict:
    err, mean_r = run_batch(net, rng, n, learn=False, explore=False)
    ok = (err[:, 0] < CLOSE[0]) & (err[:, 1] < CLOSE[1])
    return dict(
        reached=float(ok.mean()),
        pos_err_mm_median=float(np.median(err[:, 0]) * 1000),
        pos_err_mm_p90=float(np.quantile(err[:, 0], 0.9) * 1000),
        rot_err_deg_median=float(np.degrees(np.median(err[:, 1]))),
        reward=mean_r,
    )
