"""The executive module (thesis 5.1.1): two CACLA networks, reach and grasp, and the
sequence that runs them. Pure numpy; the simulator is reached only through joint angles
in and joint targets out, so the same object drives the robot, the demonstrator and a
ROS node.

What is learned and what is designed
------------------------------------
Learned by CACLA (mns_ros.motor.reach_training, mns_ros.motor.grasp_training):
- reach network: the arm. State = the 7 arm angles (rescaled to [-1, 1]), the error of
  the hand pose against the current target pose (position / 5 cm, rotation vector /
  0.5 rad, root frame; the hand pose comes from the joint angles through the arm's own
  forward model, :mod:`mns_ros.sim.kinematics`), the grasp type (one-hot). Action = 7
  joint increments in [-1, 1] x a step size that shrinks with the remaining error
  (:func:`reach_step`). It brings the hand to each target of the sequence: pre-grasp,
  grasp, lift.
- grasp network: the hand. State = the grasp type (one-hot) and the object's size
  within its range (on the type's own input, :func:`grasp_state`). Action = the closure:
  5 synergy values (thumb proximal, thumb distal, index+middle proximal, index+middle
  distal, ring+little; see SYNERGIES), each how far its fingers close from the
  pre-shape toward their limit (:func:`closure_target`), chosen once when the hand has
  arrived; the command
  then moves toward it by at most DQ_HAND per control step for N_CLOSE steps
  (:func:`hand_command`), so the fingers close over 6 steps and squeeze where the object
  stops them. One decision per grasp judged by its outcome: CACLA with gamma = 0 (a
  per-step closure network with proprioceptive input learned far worse in the time
  budget -- docs/BODY.md).
Designed (mns_ros.sim.tasks): where the hand goes for each grasp type (target poses),
the hand's pre-shape while reaching, and the phase switching below.

The sequence (one step = one control step of the simulator, 80 ms):
REACH (target pre-grasp, hand opening into the pre-shape) -> APPROACH (target grasp)
-> GRASP (arm still, grasp network closes the hand) -> LIFT (a target rising 2 cm per
step to 8 cm above the grasp, hand held) -> done. A phase ends when its target is reached within
tolerance or after its step
budget; sequences are 21-40 steps (the power grasp 32-34: its approach ends on its budget).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..body import GRASPS, N_ARM, N_JOINTS, grasp_index
from ..models.cacla import CACLA
from ..models.io import ModelFileError, load_npz, save_npz
from ..sim import kinematics as kin
from ..sim import tasks

N_ARM, N_HAND = N_ARM, N_JOINTS - N_ARM
LO, HI = kin.JOINT_RANGE[:, 0], kin.JOINT_RANGE[:, 1]
DQ_ARM = 0.15  # rad per control step at |a| = 1, far from the target
DQ_APPROACH = 0.04  # at most this during the approach: the hand comes in slowly
DQ_HAND = 0.35
N_CLOSE = 6  # closure steps of the grasp network
POS_SCALE, ROT_SCALE = 0.05, 0.5  # coarse error scales
POS_FINE, ROT_FINE = 0.01, 0.1  # fine error scales (saturate at 1)

N_REACH_STATE = N_ARM + 3 + 3 + 3 + 3 + len(GRASPS)
N_GRASP_STATE = 2 * len(GRASPS)

# Phase budgets (steps) and tolerances (m, rad) for a target to count as reached.
PHASES = ("reach", "approach", "grasp", "lift", "done")
BUDGET = {"reach": 14, "approach": 12, "grasp": N_CLOSE, "lift": 8}
TOLERANCE = {"reach": (0.012, 0.12), "approach": (0.0025, 0.05), "lift": (0.012, 0.12)}
TARGET_OF = {"reach": "pregrasp", "approach": "grasp", "lift": "lift"}
PRESHAPE_STEPS = 6  # the hand reaches its pre-shape over this many reach steps
LIFT_RATE = 0.02  # m per step: the lift target rises from the grasp pose to 8 cm


def rescale(q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Angles to [-1, 1] over [lo, hi] (the thesis's per-DoF rescaling)."""
    return 2.0 * (q - lo) / (hi - lo) - 1.0


def one_hot(grasp: np.ndarray | int, n: int = len(GRASPS)) -> np.ndarray:
    g = np.asarray(grasp, dtype=int)
    return np.eye(n)[g]


def reach_state(
    q_arm: np.ndarray,
    grasp: np.ndarray | int,
    point: np.ndarray,
    p_target: np.ndarray,
    R_target: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(state (..., 22), position error (..., 3) m, rotation error (..., 3) rad). The pose
    error enters twice: coarse (5 cm, 0.5 rad per unit) and fine (1 cm, 0.1 rad per unit,
    saturating at 1) so that the last millimetres still move the inputs."""
    e_p, e_r = kin.pose_error(q_arm, point, p_target, R_target)
    g = np.broadcast_to(one_hot(grasp), q_arm.shape[:-1] + (len(GRASPS),))
    s = np.concatenate(
        [
            rescale(q_arm, LO[:N_ARM], HI[:N_ARM]),
            np.clip(e_p / POS_SCALE, -5, 5),
            np.clip(e_r / ROT_SCALE, -5, 5),
            np.tanh(e_p / POS_FINE),
            np.tanh(e_r / ROT_FINE),
            g,
        ],
        axis=-1,
    )
    return s, e_p, e_r


def reach_step(e_p: np.ndarray, e_r: np.ndarray, approach=False) -> np.ndarray:
    """Joint step (rad) that |a| = 1 stands for: DQ_ARM far from the target, shrinking in
    proportion to the remaining error below 5 cm (or 0.5 rad), down to DQ_ARM / 40. With
    the logarithmic reward this makes the reach problem look the same at every scale, so
    the network's precision is relative to the error it corrects.

    During the approach (``approach`` true, per episode for a batch) the step is at most
    DQ_APPROACH (about 1 cm of hand travel): the hand meets the object at a walk. At full
    step the hand covered 4 cm of the 6 cm approach in one control step, and where the
    thumb touched the can first it knocked the can over (2 of 16 power grasps; with the
    cap 0 of 16, and side and precision 16 of 16, measured with one trained policy)."""
    d = np.linalg.norm(e_p, axis=-1) / POS_SCALE + np.linalg.norm(e_r, axis=-1) / ROT_SCALE
    step = DQ_ARM * np.clip(d, 0.025, 1.0)
    return np.where(approach, np.minimum(step, DQ_APPROACH), step)


# The closure's degrees of freedom (hand synergies), each closing its motors from the
# pre-shape toward their upper (closed) limit: thumb proximal, thumb distal, index and
# middle proximal together, index and middle distal together, ring and little (pinky).
# The finger spread and the thumb's opposition keep their pre-shape values (a design
# choice of each grasp type, like the pre-shape itself).
SYNERGIES = np.zeros((N_HAND, 5))
for _row, _col in ((2, 0), (3, 1), (4, 2), (6, 2), (5, 3), (7, 3), (8, 4)):
    SYNERGIES[_row, _col] = 1.0
N_GRASP_ACTION = SYNERGIES.shape[1]


def closure_target(a: np.ndarray, preshape: np.ndarray) -> np.ndarray:
    """The hand posture an action stands for: synergy k closes its motors by the fraction
    c_k = clip(0.5 + 0.75 a_k, 0, 1) of the way from the pre-shape to the closed limit
    (a = 0: half closed; a >= 2/3: closed as far as the joints go, a firm squeeze)."""
    c = np.clip(0.5 + 0.75 * np.clip(a, -1, 1), 0.0, 1.0)
    frac = SYNERGIES @ c  # per motor; 0 for motors outside the synergies
    return preshape + frac * (HI[N_ARM:] - preshape)


def hand_command(cmd_hand: np.ndarray, a: np.ndarray, preshape: np.ndarray) -> np.ndarray:
    """Move the hand command toward :func:`closure_target` by at most DQ_HAND per step
    (the fingers close over several steps instead of striking the object)."""
    return cmd_hand + np.clip(closure_target(a, preshape) - cmd_hand, -DQ_HAND, DQ_HAND)


def size_feature(grasp: str, size) -> float:
    """The object's characteristic size within its range, in [-1, 1] (can radius, card
    thickness, ball radius)."""
    k = {"power": 0, "side": 1, "precision": 0}[grasp]
    lo, hi = tasks.SIZE_RANGES[grasp][k]
    return float(2.0 * (float(np.asarray(size).ravel()[k]) - lo) / (hi - lo) - 1.0)


def grasp_state(grasp: int, size_feat: float) -> np.ndarray:
    """(6,) state of the grasp network: the grasp type (one-hot) and the object's size
    within its range, given on the grasp type's own input (one-hot x size). The three
    types' inputs are orthogonal, so learning one grasp moves the others' closures little
    (with the size on a shared input, all types drifted to the power grasp's closure)."""
    h = one_hot(grasp)
    return np.concatenate([h, h * size_feat])


@dataclass
class ObjectInfo:
    """What the executive needs of its target object, in the acting arm's root frame."""

    grasp: str
    position: np.ndarray
    size: np.ndarray
    yaw: float = 0.0


@dataclass
class _Episode:
    grasp: str
    g: int
    targets: dict
    size_feat: float
    phase: str = "reach"
    k: int = 0  # steps in the current phase
    steps: int = 0
    cmd: np.ndarray | None = None
    start_hand: np.ndarray | None = None
    closure: np.ndarray | None = None
    log: list = field(default_factory=list)


class ExecutivePolicy:
    """Reach + grasp actors and the grasp sequence. :meth:`begin` a grasp, then call
    :meth:`step` with the measured joint angles once per control step until :attr:`done`.
    Deterministic (no exploration) unless ``explore`` is set on the networks."""

    def __init__(self, reach: CACLA, grasp: CACLA, meta: dict[str, Any] | None = None):
        if reach.n_state != N_REACH_STATE or reach.n_action != N_ARM:
            raise ValueError(
                f"reach network must map {N_REACH_STATE} -> {N_ARM}, "
                f"got {reach.n_state} -> {reach.n_action}"
            )
        if grasp.n_state != N_GRASP_STATE or grasp.n_action != N_GRASP_ACTION:
            raise ValueError(
                f"grasp network must map {N_GRASP_STATE} -> {N_GRASP_ACTION}, "
                f"got {grasp.n_state} -> {grasp.n_action}"
            )
        self.reach, self.grasp = reach, grasp
        self.meta = dict(meta or {})
        self.explore_reach = False
        self.explore_grasp = False
        self.episode: _Episode | None = None

    # --- one grasp ----------------------------------------------------------------------
    def begin(self, obj: ObjectInfo, q: np.ndarray) -> None:
        """Start a grasp sequence on ``obj`` from the measured posture ``q`` (16)."""
        g = grasp_index(obj.grasp)
        q = np.asarray(q, dtype=float)
        targets = tasks.grasp_targets(obj.grasp, obj.position, obj.size, obj.yaw)
        self.episode = _Episode(
            obj.grasp,
            g,
            targets,
            size_feature(obj.grasp, obj.size),
            cmd=q.copy(),
            start_hand=q[N_ARM:].copy(),
        )

    @property
    def done(self) -> bool:
        return self.episode is None or self.episode.phase == "done"

    @property
    def phase(self) -> str:
        return "done" if self.episode is None else self.episode.phase

    def step(self, q: np.ndarray) -> np.ndarray:
        """Next 16 joint targets from the measured joint angles ``q`` (radians)."""
        ep = self.episode
        if ep is None:
            raise ValueError("no grasp begun: call begin() first")
        q = np.asarray(q, dtype=float)
        if q.shape != (N_JOINTS,):
            raise ValueError(f"q must be {N_JOINTS} joint angles, got shape {q.shape}")
        if ep.phase == "done":
            return ep.cmd.copy()
        self._advance_phase(q)
        if ep.phase == "done":
            return ep.cmd.copy()
        cmd = ep.cmd.copy()
        if ep.phase == "grasp":
            if ep.k == 0:  # the grasp network decides the closure once per grasp
                s = grasp_state(ep.g, ep.size_feat)
                ep.closure = self.grasp.act(s, explore=self.explore_grasp)
                ep.log.append(("grasp", s, ep.closure))
            else:
                ep.log.append(("close", None, None))
            cmd[N_ARM:] = hand_command(ep.cmd[N_ARM:], ep.closure, tasks.preshape(ep.grasp))
        else:
            t = self.target(ep.phase, ep.k)
            s, e_p, e_r = reach_state(q[:N_ARM], ep.g, t.point, t.position, t.rotation)
            a = self.reach.act(s, explore=self.explore_reach)  # executed action, in [-1, 1]
            cmd[:N_ARM] = np.clip(
                q[:N_ARM] + reach_step(e_p, e_r, ep.phase == "approach") * a, LO[:N_ARM], HI[:N_ARM]
            )
            if ep.phase == "reach":
                f = min(1.0, (ep.k + 1) / PRESHAPE_STEPS)
                cmd[N_ARM:] = ep.start_hand + f * (tasks.preshape(ep.grasp) - ep.start_hand)
            ep.log.append((ep.phase, s, a))
        ep.cmd = cmd
        ep.k += 1
        ep.steps += 1
        return cmd.copy()

    def target(self, phase: str, k: int | None = None) -> tasks.HandTarget:
        """The hand target of a reach phase; during the lift, at step ``k`` (None: its
        end), a target rising LIFT_RATE per step so the object is not yanked."""
        ep = self.episode
        t = ep.targets[TARGET_OF[phase]]
        if phase == "lift" and k is not None:
            g = ep.targets["grasp"]
            up = min(tasks.LIFT, LIFT_RATE * (k + 1))
            t = tasks.HandTarget(t.point, g.position + np.array([0.0, 0.0, up]), t.rotation)
        return t

    def pose_error(self, q: np.ndarray, phase: str | None = None) -> tuple[float, float]:
        """(position m, angle rad) of the hand against the (final) target of ``phase``."""
        ep = self.episode
        t = self.target(phase or ep.phase)
        e_p, e_r = kin.pose_error(np.asarray(q)[:N_ARM], t.point, t.position, t.rotation)
        return float(np.linalg.norm(e_p)), float(np.linalg.norm(e_r))

    def _advance_phase(self, q: np.ndarray) -> None:
        ep = self.episode
        while ep.phase != "done":
            if ep.phase == "grasp":
                finished = ep.k >= BUDGET["grasp"]
            else:
                ep_pos, ep_rot = self.pose_error(q)
                tol_p, tol_r = TOLERANCE[ep.phase]
                reached = ep_pos < tol_p and ep_rot < tol_r
                # the pre-shape must be complete before leaving the reach phase
                if ep.phase == "reach" and ep.k < PRESHAPE_STEPS:
                    reached = False
                finished = reached or ep.k >= BUDGET[ep.phase]
            if not finished:
                return
            ep.phase = PHASES[PHASES.index(ep.phase) + 1]
            ep.k = 0
            if ep.phase == "grasp":
                ep.cmd[:N_ARM] = q[:N_ARM]  # hold the arm where it is

    # --- files --------------------------------------------------------------------------
    def save(self, path: str) -> None:
        save_npz(
            path,
            KIND,
            VERSION,
            {**self.reach.arrays("reach_"), **self.grasp.arrays("grasp_")},
            meta={"reach": self.reach.hyper(), "grasp": self.grasp.hyper(), **self.meta},
        )

    @classmethod
    def load(cls, path: str, seed: int = 0) -> ExecutivePolicy:
        """A saved policy; ``seed`` seeds both networks' exploration noise (used only
        when exploring, e.g. when training continues)."""
        arrays, meta, _ = load_npz(
            path, KIND, VERSION, required=("reach_actor_W1", "grasp_actor_W1")
        )
        rng = np.random.default_rng(seed)
        reach = CACLA.from_arrays(arrays, meta.get("reach", {}), "reach_", str(path), rng=rng)
        grasp = CACLA.from_arrays(arrays, meta.get("grasp", {}), "grasp_", str(path), rng=rng)
        try:
            return cls(reach, grasp, {k: v for k, v in meta.items() if k not in ("reach", "grasp")})
        except ValueError as exc:
            raise ModelFileError(f"{path}: {exc}") from None


KIND = "executive_policy"
VERSION = 1


def new_networks(
    seed: int, n_hidden_reach: int = 64, n_hidden_grasp: int = 64
) -> tuple[CACLA, CACLA]:
    rng = np.random.default_rng(seed)
    # gamma = 0: each reach step is judged by the progress it makes (the reward is the
    # drop of a logarithmic pose distance); longer horizons learned markedly worse here.
    # The updates of a batch of 128 are summed: twice these rates diverged for 4 of 5 seeds.
    reach = CACLA(
        N_REACH_STATE,
        N_ARM,
        n_hidden_reach,
        alpha_actor=0.0005,
        alpha_critic=0.001,
        gamma=0.0,
        sigma=0.3,
        rng=rng,
        batch_mean=False,
    )
    grasp = CACLA(
        N_GRASP_STATE,
        N_GRASP_ACTION,
        n_hidden_grasp,
        alpha_actor=0.05,
        alpha_critic=0.05,
        gamma=0.0,
        sigma=0.4,
        rng=rng,
    )
    return reach, grasp
