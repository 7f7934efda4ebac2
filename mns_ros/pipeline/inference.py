"""The trained model at work, in pure numpy: the same functions serve the offline pipeline
(training, evaluation, reports) and the live nodes, one step or one sequence at a time.

    motor step  s (16,)  --F5 MSOM-->  d (144,)  --k-WTA-->  F5 code        (AreaCoder)
    retina step r (40,)  --STSp MSOM-> d (256,)  --k-WTA-->  STSp code      (AreaCoder)
    STSp code  --BAL backward-->  x^B (144,)  --k-WTA-->  mirror code      (Mind.mirror)
    F5 code    --BAL forward-->   y^F (256,)  --k-WTA-->  expected visual  (Mind.expected_visual)
    [STSp code, F5 code] --STSa--> a (N,)     --k-WTA-->  STSa code        (Mind.stsa)
    mirror code -> grasp type and scores      (Readout.from_mirror)
    STSa code   -> grasp type and scores      (Readout.from_stsa)

Codes are passed as ``active``: the ascending indices of the k winning units, exactly the
``active`` field of ``mns_msgs/SparseCode``.

Binarisation of the mirror activity: k-WTA of x^B with the F5 map's k (the k largest
activations; a tie goes to the lower unit index). Why not the thesis's correct-half rule
(x^B >= 0.5), which the BAL measures (patSucc, bitSucc) keep using:
- a mirror code is then the same kind of object as a motor code (exactly k of 144 units),
  so /f5/mirror and /f5/code compare unit by unit and the read-out is an overlap;
- the half rule can leave an unfamiliar view with no active unit at all (or with many),
  and recognition would be undefined;
- wherever the half rule reproduces a k-unit target exactly (patSucc = 1 for that pattern),
  the k largest activations are exactly those units, so both binarisations agree.
The expected visual code is binarised likewise with the STSp map's k.

Sequence = steps: ``AreaCoder.encode(seq)`` is ``reset()`` followed by ``step()`` over the
sequence, the very calls a node makes; the code after the last step is the sequence code
(the map's response after the last step, thesis 5.1.2). Everything above the maps is a
function of codes alone, so the final /f5/mirror code of a live sequence is, by
construction, ``Mind.mirror`` of the final STSp code (tested in test_pipeline_inference).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..body import GRASPS, N_JOINTS, N_RETINA, PERSPECTIVES
from ..data.dataset import to_unit
from ..models.bal import BAL
from ..models.io import ModelFileError, load_npz, save_npz
from ..models.kwta import code_from_indices, kwta_indices
from ..models.msom import MSOM
from ..models.som import STSa

READOUT_KIND = "mns_readout"
READOUT_VERSION = 1


# ---------------------------------------------------------------------------- encoding
@dataclass(frozen=True)
class Encoding:
    """How raw sensor values become the [-1, 1] inputs of the maps (thesis 5.1.1), from the
    dataset the run was trained on: joint angles (radians) per DoF by ``joint_range``,
    retina pixels per coordinate by ``retina_range``, with the dataset's own mapping
    (:func:`mns_ros.data.dataset.to_unit`: clipped to [-1, 1], float32)."""

    joint_names: tuple[str, ...]
    joint_range: np.ndarray  # (16, 2) radians -> -1, 1
    retina_range: np.ndarray  # (40, 2) pixels -> -1, 1

    def __post_init__(self):
        jr = np.asarray(self.joint_range, dtype=np.float64)
        rr = np.asarray(self.retina_range, dtype=np.float64)
        if len(self.joint_names) != N_JOINTS or jr.shape != (N_JOINTS, 2):
            raise ValueError(
                f"encoding: expected {N_JOINTS} joint names and a ({N_JOINTS}, 2) "
                f"joint_range, got {len(self.joint_names)} and {jr.shape}"
            )
        if rr.shape != (N_RETINA, 2):
            raise ValueError(f"encoding: expected a ({N_RETINA}, 2) retina_range, got {rr.shape}")
        for name, r in (("joint_range", jr), ("retina_range", rr)):
            if not np.isfinite(r).all() or (r[:, 1] <= r[:, 0]).any():
                raise ValueError(f"encoding: {name} must be finite with low < high in every row")
        object.__setattr__(self, "joint_names", tuple(str(n) for n in self.joint_names))
        object.__setattr__(self, "joint_range", jr)
        object.__setattr__(self, "retina_range", rr)

    def motor(self, radians) -> np.ndarray:
        """(..., 16) joint angles in ``joint_names`` order -> [-1, 1]."""
        return to_unit(radians, self.joint_range)

    def retina(self, pixels) -> np.ndarray:
        """(..., 40) retina pixels (u, v per point) -> [-1, 1]."""
        return to_unit(pixels, self.retina_range)

    def to_json(self) -> dict:
        return {
            "joint_names": list(self.joint_names),
            "joint_range": self.joint_range.tolist(),
            "retina_range": self.retina_range.tolist(),
            "grasps": list(GRASPS),
            "perspectives": list(PERSPECTIVES),
        }

    @classmethod
    def from_json(cls, d: dict) -> Encoding:
        return cls(tuple(d["joint_names"]), np.array(d["joint_range"]), np.array(d["retina_range"]))

    @classmethod
    def from_dataset(cls, ds) -> Encoding:
        return cls(ds.joint_names, ds.joint_range, ds.retina_range)


# ---------------------------------------------------------------------------- maps
RESPONSES = ("last", "peak")


class AreaCoder:
    """An MSOM with its k-WTA: F5 (motor) or STSp (visual). ``reset()`` at a sequence
    start, ``step(s)`` per input -> the active units of the code after that step.

    ``response`` says what the k-WTA selects from:
    - ``"last"`` (the thesis, 5.1.2): the map's distances d (eq. 3.29) after the current
      step; the sequence code is the k-WTA of d after the last step;
    - ``"peak"`` (ours, a named option): each unit's smallest distance so far in the
      sequence, min_t d_i(t) - equivalently its peak activation max_t y_i(t) (eq. 3.28);
      the sequence code is then the k units that responded most strongly at any step,
      about the trail of winners the sequence left on the map (why, measured:
      docs/MIND.md, "Why the thesis's model misses held-out recognition").
    ``distances`` holds what the k-WTA last selected from (d, or the running minimum)."""

    def __init__(self, msom: MSOM, k: int, area: str, response: str = "last"):
        if not 1 <= int(k) <= msom.n_units:
            raise ValueError(f"k: expected 1..{msom.n_units} for the {area} map, got {k!r}")
        if response not in RESPONSES:
            raise ValueError(
                f"response: expected one of {', '.join(RESPONSES)} for the {area} map, "
                f"got {response!r}"
            )
        self.msom = msom
        self.k = int(k)
        self.area = area
        self.response = response
        self.distances: np.ndarray | None = None  # what the last k-WTA selected from

    @property
    def n_units(self) -> int:
        return self.msom.n_units

    def reset(self) -> None:
        self.msom.reset()
        self.distances = None

    def step(self, s) -> np.ndarray:
        """(k,) ascending active units after one input (eq. 3.29 then k-WTA)."""
        d = self.msom.step(s)  # a new array
        if self.response == "peak" and self.distances is not None:
            d = np.minimum(self.distances, d)
        self.distances = d
        return kwta_indices(d, self.k)

    def encode(self, seq) -> np.ndarray:
        """(k,) the sequence code: reset, then every step; the code after the last one."""
        seq = np.asarray(seq, dtype=np.float64)
        if seq.ndim != 2 or seq.shape[0] < 1:
            raise ValueError(f"seq: expected (T >= 1, {self.msom.dim}), got shape {seq.shape}")
        self.reset()
        for s in seq:
            active = self.step(s)
        return active

    def encode_all(self, sequences) -> np.ndarray:
        """(n, k) codes of many sequences (``encode`` one after another)."""
        return np.array([self.encode(s) for s in sequences], dtype=np.int64).reshape(-1, self.k)


def bits(active, n_units: int) -> np.ndarray:
    """Binary float vector (n_units,) of a code given by its active units."""
    return code_from_indices(np.asarray(active, dtype=np.int64), n_units).astype(np.float64)


def top_k(values: np.ndarray, k: int) -> np.ndarray:
    """(k,) ascending indices of the k largest values (ties to the lower index)."""
    return kwta_indices(-np.asarray(values, dtype=np.float64), k)


# ---------------------------------------------------------------------------- read-out
class Readout:
    """Grasp-type read-out of codes, from what the run saw in training.

    From a mirror code (``from_mirror``): the score of grasp type g is the largest overlap
    of the code with the training motor codes of type g (in units), and the scores are
    normalised to sum to 1 (uniform if the code overlaps no training code). The
    recognised type, the argmax, is thus the type of the nearest training motor code
    (most shared units; a tie goes to the lower type index).

    From an STSa code (``from_stsa``): each STSa unit carries the grasp-type histogram of
    the training inputs it won; the scores of a code are the normalised sum of its active
    units' histograms (uniform if none of them ever won)."""

    def __init__(self, motor_codes, motor_grasp, stsa_grasp_hits, stsa_perspective_hits):
        self.motor_codes = np.asarray(motor_codes, dtype=np.uint8)
        self.motor_grasp = np.asarray(motor_grasp, dtype=np.int64)
        self.stsa_grasp_hits = np.asarray(stsa_grasp_hits, dtype=np.float64)
        self.stsa_perspective_hits = np.asarray(stsa_perspective_hits, dtype=np.float64)
        n = len(self.motor_codes)
        if self.motor_codes.ndim != 2 or n == 0 or self.motor_grasp.shape != (n,):
            raise ValueError(
                f"readout: expected (n >= 1, units) motor codes and (n,) grasp types, "
                f"got {self.motor_codes.shape} and {self.motor_grasp.shape}"
            )
        if self.motor_grasp.min() < 0 or self.motor_grasp.max() >= len(GRASPS):
            raise ValueError(f"readout: grasp types must be 0..{len(GRASPS) - 1}")
        if (
            self.stsa_grasp_hits.ndim != 2
            or self.stsa_grasp_hits.shape[1] != len(GRASPS)
            or self.stsa_perspective_hits.shape != (len(self.stsa_grasp_hits), len(PERSPECTIVES))
        ):
            raise ValueError(
                "readout: STSa hits must be (units, 3) by grasp and (units, 4) by perspective"
            )
        self._codes_f = self.motor_codes.astype(np.float64)

    @staticmethod
    def _normalise(s: np.ndarray) -> np.ndarray:
        total = s.sum()
        return s / total if total > 0 else np.full(len(s), 1.0 / len(s))

    def from_mirror(self, active) -> tuple[int, np.ndarray]:
        """(grasp index, (3,) scores) of a mirror (or any F5) code."""
        overlap = self._codes_f[:, np.asarray(active, dtype=np.int64)].sum(axis=1)
        s = np.zeros(len(GRASPS))
        np.maximum.at(s, self.motor_grasp, overlap)
        p = self._normalise(s)
        return int(np.argmax(p)), p

    def from_stsa(self, active) -> tuple[int, np.ndarray]:
        """(grasp index, (3,) scores) of an STSa code."""
        p = self._normalise(self.stsa_grasp_hits[np.asarray(active, dtype=np.int64)].sum(axis=0))
        return int(np.argmax(p)), p

    def perspective_from_stsa(self, active) -> tuple[int, np.ndarray]:
        """(perspective index, (4,) scores): what an STSa code says about the viewpoint
        (an invariant code should say little)."""
        p = self._normalise(
            self.stsa_perspective_hits[np.asarray(active, dtype=np.int64)].sum(axis=0)
        )
        return int(np.argmax(p)), p

    def save(self, path) -> None:
        save_npz(
            path,
            READOUT_KIND,
            READOUT_VERSION,
            {
                "motor_codes": self.motor_codes,
                "motor_grasp": self.motor_grasp,
                "stsa_grasp_hits": self.stsa_grasp_hits,
                "stsa_perspective_hits": self.stsa_perspective_hits,
            },
            {
                "rule_mirror": "argmax over grasp types of the largest overlap with a training "
                "motor code",
                "rule_stsa": "argmax of the summed grasp histograms of the active STSa units",
            },
        )

    @classmethod
    def load(cls, path) -> Readout:
        arrays, _, _ = load_npz(
            path,
            READOUT_KIND,
            READOUT_VERSION,
            required=("motor_codes", "motor_grasp", "stsa_grasp_hits", "stsa_perspective_hits"),
        )
        try:
            return cls(
                arrays["motor_codes"],
                arrays["motor_grasp"],
                arrays["stsa_grasp_hits"],
                arrays["stsa_perspective_hits"],
            )
        except ValueError as exc:
            raise ModelFileError(f"{os.fspath(path)}: {exc}") from None


# ---------------------------------------------------------------------------- the mind
@dataclass
class Observation:
    """What one visual sequence (or one step of it) evokes."""

    stsp: np.ndarray  # (k,) STSp code
    x_B: np.ndarray  # (144,) BAL backward activity
    mirror: np.ndarray  # (k,) mirror code
    stsa: np.ndarray  # (k,) STSa code
    grasp_mirror: int
    scores_mirror: np.ndarray
    grasp_stsa: int
    scores_stsa: np.ndarray


class Mind:
    """All trained parts of one run: the F5 and STSp coders, the live PF BAL net (one net),
    the STSa map with its k, the read-out and the input encoding."""

    def __init__(
        self,
        f5: AreaCoder,
        stsp: AreaCoder,
        pf: BAL,
        stsa: STSa,
        k_stsa: int,
        readout: Readout | None,
        encoding: Encoding,
        stsa_motor: str = "mirror",
        stsa_motor_weight: float = 1.0,
    ):
        if pf.n_nets != 1:
            raise ValueError(f"pf: the live graph runs one BAL net, got {pf.n_nets}")
        if (pf.n_x, pf.n_y) != (f5.n_units, stsp.n_units):
            raise ValueError(
                f"pf: BAL is {pf.n_x}-{pf.n_h}-{pf.n_y}, the maps have "
                f"{f5.n_units} (F5) and {stsp.n_units} (STSp) units"
            )
        if stsa.dim != stsp.n_units + f5.n_units and stsa.dim != stsp.n_units:
            raise ValueError(
                f"stsa: input dimension {stsa.dim}, expected {stsp.n_units + f5.n_units} "
                f"(STSp + F5 codes) or {stsp.n_units} (STSp only)"
            )
        if not 1 <= int(k_stsa) <= stsa.n_units:
            raise ValueError(f"k_stsa: expected 1..{stsa.n_units}, got {k_stsa!r}")
        self.f5, self.stsp, self.pf, self.stsa_map = f5, stsp, pf, stsa
        self.k_stsa = int(k_stsa)
        self.readout: Readout | None = None
        if readout is not None:
            self.set_readout(readout)
        self.encoding = encoding
        self.stsa_motor = stsa_motor
        if not np.isfinite(stsa_motor_weight) or stsa_motor_weight <= 0:
            raise ValueError(
                f"stsa_motor_weight: expected a positive number, got {stsa_motor_weight!r}"
            )
        self.stsa_motor_weight = float(stsa_motor_weight)

    def set_readout(self, readout: Readout) -> None:
        """The read-out (training needs the trained STSa map to make it: see
        pipeline.train.level4); ValueError if it does not fit the maps."""
        if (
            readout.motor_codes.shape[1] != self.f5.n_units
            or len(readout.stsa_grasp_hits) != self.stsa_map.n_units
        ):
            raise ValueError("readout: does not match the F5 and STSa maps")
        self.readout = readout

    @property
    def stsa_uses_motor(self) -> bool:
        return self.stsa_map.dim == self.stsp.n_units + self.f5.n_units

    def mirror(self, stsp_active) -> tuple[np.ndarray, np.ndarray]:
        """Mirror activity of an STSp code: (x^B (144,), mirror code (k,)) - BAL backward
        (Table 3.2: h^B = s(W_OH' [y;1]), x^B = s(W_HI' [h^B;1])), then k-WTA."""
        _, x_B = self.pf.backward(bits(stsp_active, self.stsp.n_units))
        x_B = x_B[0]
        return x_B, top_k(x_B, self.f5.k)

    def expected_visual(self, f5_active) -> tuple[np.ndarray, np.ndarray]:
        """What a motor code leads the robot to expect to see: (y^F (256,), code (k,))."""
        _, y_F = self.pf.forward(bits(f5_active, self.f5.n_units))
        y_F = y_F[0]
        return y_F, top_k(y_F, self.stsp.k)

    def stsa_input(self, stsp_active, f5_active=None) -> np.ndarray:
        """The STSa input: the STSp code followed by the F5 code (thesis 5.1.4), the latter
        scaled by ``stsa_motor_weight`` (1: plain concatenation); the F5 part is left out
        for a map trained without motor input."""
        x = bits(stsp_active, self.stsp.n_units)
        if not self.stsa_uses_motor:
            return x
        if f5_active is None:
            raise ValueError("f5_active: this STSa map takes the F5 code as well")
        return np.concatenate([x, self.stsa_motor_weight * bits(f5_active, self.f5.n_units)])

    def stsa(self, stsp_active, f5_active=None) -> tuple[np.ndarray, np.ndarray]:
        """(a (N,) of eq. 5.1, STSa code (k,)) for an STSp code and the F5 code (mirror
        code when observing)."""
        a = self.stsa_map.activation(self.stsa_input(stsp_active, f5_active))
        return a, top_k(a, self.k_stsa)

    def observe_step(self, retina) -> Observation:
        """One visual step through the whole observation path (STSp step, mirror, STSa,
        recognitions). Call ``stsp.reset()`` at a sequence start."""
        return self.observe_code(self.stsp.step(retina))

    def observe_code(self, stsp_active) -> Observation:
        x_B, mirror = self.mirror(stsp_active)
        _, stsa = self.stsa(stsp_active, mirror)
        g_m, s_m = self.readout.from_mirror(mirror)
        g_s, s_s = self.readout.from_stsa(stsa)
        return Observation(np.asarray(stsp_active), x_B, mirror, stsa, g_m, s_m, g_s, s_s)

    def observe(self, visual_seq) -> Observation:
        """A whole visual sequence (T, 40): its final STSp code and what it evokes."""
        return self.observe_code(self.stsp.encode(visual_seq))
