"""The mirror system developing as the robot grasps (pure numpy; the learning nodes use
these and stay thin): the thesis's order of learning (5.1.5) - the maps self-organise on
the robot's own movement and its own view of it, the association forms from
self-observation, STSa last - counted in the robot's own grasps instead of epochs.

The schedule over ``grasps`` own grasps (:class:`Schedule`, fractions of it):
- F5 and STSp learn during the first half (``maps_until``): each completed own grasp is
  presented (F5: its motor sequence; STSp: its four views), together with grasps drawn
  from a bounded replay memory, the neighbourhood shrinking with experience
  (:func:`mns_ros.models.online.experience_schedule`); then they are fixed, so the codes
  the later stages learn from do not drift;
- BAL phase 1 (the self view, 1:1) until ``phase1_until``, phase 2 (all four views, 1:4)
  after: each grasp's pairs join a bounded replay memory, which BAL is trained on for a
  few epochs of ``per_grasp`` pairs per grasp, going through a small memory as many times
  as that takes (the many epochs of the batch schedule, spread over the grasps: 1,200
  presentations per grasp, about what phase 1's 1,200 epochs of ~40 pairs give over its
  ~45 grasps);
- STSa from ``stsa_from`` on, on the (STSp code, mirror code) pair of every view; the
  read-out counts what it learned from (grasp types are known for the robot's own grasps).

Every learner is deterministic given its seed and the order of the grasps, so a bag of a
development replayed into learning nodes gives the same weights bit for bit.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from ..body import GRASPS, PERSPECTIVES
from ..models.bal import BAL
from ..models.msom import MSOM
from ..models.online import ReplayMemory, bal_learn, experience_schedule, msom_learn, stsa_learn
from ..models.som import STSa
from .inference import AreaCoder, Readout, bits

__all__ = ["MapLearner", "PathwayLearner", "ReadoutLearner", "Schedule", "StsaLearner", "fresh"]


@dataclass(frozen=True)
class Schedule:
    """Which stage learns at the robot's n-th own grasp (n from 0), over ``grasps``."""

    grasps: int = 300
    maps_until: float = 0.5
    phase1_until: float = 0.65
    stsa_from: float = 0.8

    def _at(self, f: float) -> int:
        return int(round(f * self.grasps))

    def maps(self, n: int) -> bool:
        return n < self._at(self.maps_until)

    @property
    def maps_grasps(self) -> int:
        return max(1, self._at(self.maps_until))

    def bal_phase(self, n: int) -> int:
        """0 (not yet), 1 (self view) or 2 (all views)."""
        if n < self._at(self.maps_until):
            return 0
        return 1 if n < self._at(self.phase1_until) else 2

    def stsa(self, n: int) -> bool:
        return n >= self._at(self.stsa_from)

    @property
    def stsa_grasps(self) -> int:
        return max(1, self.grasps - self._at(self.stsa_from))


def fresh(model, seed: int):
    """An untrained copy of a trained model (its shape, parameters and metadata, new
    random weights from ``seed``): where development starts."""
    if isinstance(model, MSOM):
        out = MSOM(**model.params(), seed=seed)
    elif isinstance(model, STSa):
        out = STSa(**model.params(), seed=seed)
    elif isinstance(model, BAL):
        out = BAL(
            model.n_x,
            model.n_h,
            model.n_y,
            n_nets=1,
            lam=model.lam,
            seed=seed,
            lam_hidden=model.lam_hidden,
            init=model.init,
        )
    else:
        raise TypeError(f"no untrained copy of a {type(model).__name__}")
    out.meta = {**getattr(model, "meta", {}), "untrained_from_seed": int(seed)}
    return out


class MapLearner:
    """F5 or STSp learning from the robot's own grasps (see the module docstring).
    ``learn(sequences)`` takes one grasp's sequences (F5: one, STSp: one per view)."""

    def __init__(
        self,
        coder: AreaCoder,
        schedule: Schedule,
        replay: int = 100,
        per_grasp: int = 40,
        seed: int = 0,
    ):
        self.coder = coder
        self.schedule = schedule
        self.memory = ReplayMemory(replay)
        self.per_grasp = per_grasp
        self.rng = np.random.default_rng(seed)
        self.grasps = 0
        self.last_qe: float | None = None

    @property
    def sigma(self) -> float:
        m = self.coder.msom
        return experience_schedule(
            m.sigma_start, m.sigma_end, self.grasps, self.schedule.maps_grasps
        )

    def warm(self) -> None:
        """Run the learning kernels once on a copy of the map (the learner is untouched), so
        that a process's first use of numba is not the first grasp's learning step."""
        m = copy.deepcopy(self.coder.msom)
        msom_learn(m, np.zeros((2, m.dim)), m.sigma_start)

    def learn(self, sequences: list[np.ndarray]) -> bool:
        """One own grasp; True if the map learned from it (it does in the first stage)."""
        n, self.grasps = self.grasps, self.grasps + 1
        if not self.schedule.maps(n):
            return False
        sigma = experience_schedule(
            self.coder.msom.sigma_start, self.coder.msom.sigma_end, n, self.schedule.maps_grasps
        )
        qe = [msom_learn(self.coder.msom, s, sigma)["qe"].mean() for s in sequences]
        for s in self.memory.sample(self.per_grasp, self.rng):
            msom_learn(self.coder.msom, s, sigma)
        for s in sequences:
            self.memory.add(np.asarray(s, dtype=np.float64))
        self.last_qe = float(np.mean(qe))
        return True


class PathwayLearner:
    """The PF BAL net learning from the robot's own grasps: ``learn(motor, views)`` with
    the grasp's final F5 code and its final STSp code per perspective (active units)."""

    def __init__(
        self,
        bal: BAL,
        n_x: int,
        n_y: int,
        schedule: Schedule,
        replay: int = 600,
        epochs: int = 3,
        per_grasp: int = 400,
    ):
        self.bal = bal
        self.n_x, self.n_y = n_x, n_y
        self.schedule = schedule
        self.memory = ReplayMemory(replay)
        self.epochs = epochs
        self.per_grasp = per_grasp
        self.grasps = 0
        self.recent: dict[str, float] = {}

    def warm(self) -> None:
        """As :meth:`MapLearner.warm`, for the net's training and evaluation."""
        b = copy.deepcopy(self.bal)
        X, Y = np.zeros((1, self.n_x)), np.zeros((1, self.n_y))
        bal_learn(b, X, Y, 1)
        b.evaluate(X, Y)

    def learn(self, motor, views: dict[int, np.ndarray]) -> bool:
        n, self.grasps = self.grasps, self.grasps + 1
        phase = self.schedule.bal_phase(n)
        if phase == 0:
            return False
        x = bits(motor, self.n_x)
        shown = [0] if phase == 1 else [p for p in PERSPECTIVES if p in views]
        new = [(x, bits(views[p], self.n_y)) for p in shown if p in views]
        for pair in new:
            self.memory.add(pair)
        # the replay memory's own random stream is the net's: one seed reproduces it all
        for _ in range(self.epochs):
            batch = self.memory.passes(self.per_grasp, self.bal.rng)
            X = np.array([p[0] for p in batch])
            Y = np.array([p[1] for p in batch])
            bal_learn(self.bal, X, Y, 1)
        X = np.array([p[0] for p in new])
        Y = np.array([p[1] for p in new])
        ev = self.bal.evaluate(X, Y)
        self.recent = {k: float(v[0]) for k, v in ev.items()}
        return True


class ReadoutLearner:
    """What the read-out knows, from the robot's own grasps: the latest ``keep`` final F5
    codes of each grasp type (the mirror code's nearest neighbours) and the grasp-type and
    perspective histograms of the STSa units that won."""

    def __init__(self, n_f5: int, n_stsa: int, keep: int = 40):
        self.n_f5, self.keep = n_f5, keep
        self.codes: dict[int, list[np.ndarray]] = {g: [] for g in range(len(GRASPS))}
        self.g_hits = np.zeros((n_stsa, len(GRASPS)))
        self.p_hits = np.zeros((n_stsa, len(PERSPECTIVES)))

    def motor(self, grasp: int, active) -> None:
        kept = self.codes[int(grasp)]
        kept.append(bits(active, self.n_f5).astype(np.uint8))
        del kept[: max(0, len(kept) - self.keep)]

    def stsa(self, grasp: int, view: int, active) -> None:
        a = np.asarray(active, dtype=np.int64)
        self.g_hits[a, int(grasp)] += 1
        if view in PERSPECTIVES:
            self.p_hits[a, PERSPECTIVES.index(view)] += 1

    def readout(self) -> Readout | None:
        rows = [(c, g) for g, cs in self.codes.items() for c in cs]
        if not rows:
            return None
        return Readout(
            np.array([c for c, _ in rows]), np.array([g for _, g in rows]), self.g_hits, self.p_hits
        )


class StsaLearner:
    """STSa learning from the robot's own grasps: ``learn(inputs)`` with the STSa input of
    every view of one grasp (mns_ros.pipeline.inference.Mind.stsa_input)."""

    def __init__(self, stsa: STSa, schedule: Schedule):
        self.stsa = stsa
        self.schedule = schedule
        self.grasps = 0

    def warm(self) -> None:
        """As :meth:`MapLearner.warm`, for the map's SOM and lateral steps."""
        s = copy.deepcopy(self.stsa)
        stsa_learn(s, np.zeros(s.dim), s.sigma_start)

    def learn(self, inputs: list[np.ndarray]) -> bool:
        n, self.grasps = self.grasps, self.grasps + 1
        if not self.schedule.stsa(n):
            return False
        k = n - int(round(self.schedule.stsa_from * self.schedule.grasps))
        sigma = experience_schedule(
            self.stsa.sigma_start, self.stsa.sigma_end, k, self.schedule.stsa_grasps
        )
        for x in inputs:
            stsa_learn(self.stsa, x, sigma)
        return True
