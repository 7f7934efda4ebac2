"""A study that can fail (issue 15): one profile trained and evaluated over several seeds,
every figure a mean with a 95 % t-interval over the seeds.

Seed s is a whole run's seed (``train._seeds``: the split, F5, STSp, BAL and STSa seeds all
follow from it), so the intervals cover the held-out split and every model's initial
weights and presentation order. Per seed, on the same split and the same codes:

- ``heldout.<method>.<perspective>``: grasp recognition of the held-out instances' views:
  ``mirror`` (the model: STSp code -> BAL backward -> k-WTA -> nearest training motor
  code), ``stsp_nn`` (1-NN on the STSp codes, same perspective), ``retina_nn`` (1-NN on the
  raw [-1, 1] retina sequences, each resampled to ``RESAMPLE`` frames, Euclidean, same
  perspective), ``backprop`` (a plain backpropagation net visual -> motor of BAL's sizes,
  BAL's two phases and pairs, its output k-WTA'd and read like the mirror code),
  ``generec`` (GeneRec visual -> motor in BAL's place, on BAL's phase-2 pairs for
  ``GENEREC_EPOCHS`` epochs - less than BAL's budget, for cost - at the lambda of
  ``GENEREC_LAMS`` best on the train split), ``chance`` (a guess drawn from the train
  split's grasp frequencies). ``overlap.<method>.<perspective>``: the shared active units
  / k of the produced motor code with the instance's own motor code (mirror, backprop,
  generec).
- ``unseen.<perspective>``: leave one perspective out: from each BAL net's weights after
  phase 1, the live net's phase 2 on the other three views, tested on the held-out
  instances' left-out view (the STSp map, unsupervised, saw all four views; 0 deg is the
  self view phase 1 trains on, so it is never unseen: reported, flagged). ``unseen.<angle>``
  for 45, 135, 225, 315 deg: the model trained as usual, tested on fresh grasps (seed
  ``ANGLES_SEED``) turned to that angle by the dataset's own rotation method.
- ``demonstrator.<angle>`` (with a demonstrator view set): the same fresh grasps performed
  by the demonstrator arm standing at every angle, seen by the robot's eye (the live
  graph's views; pipeline.viewset); ``unseen_demonstrator.<angle>`` the intermediate ones.
- ``early``: per held-out view, the STSp map stepped through the sequence and the mirror
  code read after every step; ``stable_fraction``: the fraction of the grasp seen when the
  recognition becomes and stays right (1 when the last step is wrong), ``at_half``: right
  with half of the grasp seen, ``curve``: recognition and overlap at 10 %, 20 %, ... 100 %.
- ``stsa``: ``one_winner_fraction`` (held-out instances whose four views have one STSa
  winner), ``perspective_decodability`` (perspective read from the STSa code; chance
  0.25), ``grasp_accuracy``. ``stsa_variants.<name>``: the same for STSa trained again on
  the same maps, BAL and codes with one setting changed (``STSA_VARIANTS``: without the
  added normalisation of eq. 5.3, with the robot's own motor code or no motor input, the
  SOM rate falling as eq. 3.25).
- ``final``: only with ``final=True``: the same read-outs on the frozen test set (fresh
  grasps, seed ``FROZEN_SEED``, used nowhere else; docs/MIND.md "The frozen test set").

Resumable: every seed's result is a JSON file in OUT/seeds/, skipped when present (its
fingerprint - profile parameters, dataset checksum, study version - must match).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from ..body import GRASPS, PERSPECTIVES
from ..data.dataset import GraspDataset
from ..files import atomic_write_json, file_sha256
from ..models.backprop import BackpropNet
from ..models.generec import GeneRec
from ..models.metrics import stable_step
from . import profiles
from .evaluate import Codes, mirror_measures, stsa_measures, stsp_nn_recognition
from .inference import Encoding, Mind
from .study_report import write_study_report
from .train import _seeds, _select_rows, level2, level3, level4, prune_pairs, refit_retina
from .viewset import ViewSet, code_readout, record_view_set

STUDY_VERSION = 1
METHODS = ("mirror", "stsp_nn", "retina_nn", "backprop", "generec", "chance")
CODE_METHODS = ("mirror", "backprop", "generec")
INTERMEDIATE = (45, 135, 225, 315)
FRACTIONS = tuple(round(0.1 * i, 1) for i in range(1, 11))
RESAMPLE = 16
BACKPROP_LAM = 0.2
GENEREC_LAMS = (0.3, 0.9)
# GeneRec settles its minus phase per pattern: about 1 s an epoch on quick's sizes (576-240-
# 256, 350 pairs), against BAL's ~0.1 s a net; it gets the phase-2 pairs for GENEREC_EPOCHS
# epochs (a smaller budget than BAL's, said in the report) with a looser settling
GENEREC_EPOCHS = 60
GENEREC_SETTLE = (1e-3, 30)
# STSa again on the same codes with one setting changed (cheap: the maps and BAL are kept)
STSA_VARIANTS = {
    "normalize=none": {"stsa.normalize": "none"},
    "motor=motor": {"stsa.motor": "motor"},
    "motor=none": {"stsa.motor": "none"},
    "alpha_end=0.01": {"stsa.alpha_end": 0.01},
}
STSA_KEYS = ("one_winner_fraction", "perspective_decodability", "grasp_accuracy")
FROZEN_SEED = 7203  # the frozen test set's placement seed; used nowhere else
ANGLES_SEED = 7204  # fresh grasps for the intermediate angles
FROZEN_FILE = ("data", f"frozen_test_{FROZEN_SEED}.npz")
ANGLES_FILE = ("data", f"angles_{ANGLES_SEED}.npz")
DEMONSTRATOR_FILE = ("data", f"angles_demonstrator_{ANGLES_SEED}.npz")


class StudyError(ValueError):
    """The study cannot start or go on (the message says why)."""


# ---------------------------------------------------------------------------- intervals
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042)  # fmt: skip


def t_quantile_975(df: int) -> float:
    """The 97.5 % quantile of Student's t with ``df`` degrees of freedom (table to 30,
    then the Cornish-Fisher expansion about the normal quantile, error < 1e-3)."""
    if df < 1:
        raise ValueError(f"df: expected a positive integer, got {df!r}")
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959964
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def interval(values) -> dict[str, Any]:
    """Mean and 95 % t-interval over seeds: mean +- t(0.975, n-1) s / sqrt(n), s the
    sample standard deviation; NaN values (not measured) left out. One value: the interval
    is the value itself (n says so); none: NaNs as None."""
    a = np.asarray([v for v in values if v is not None], dtype=float)
    a = a[np.isfinite(a)]
    n = int(a.size)
    if n == 0:
        return {"mean": None, "ci_low": None, "ci_high": None, "n": 0}
    m = float(a.mean())
    if n == 1:
        return {"mean": m, "ci_low": m, "ci_high": m, "n": 1}
    half = t_quantile_975(n - 1) * float(a.std(ddof=1)) / math.sqrt(n)
    return {"mean": m, "ci_low": m - half, "ci_high": m + half, "n": n}


# ---------------------------------------------------------------------------- baselines
def resample(seq: np.ndarray, n: int = RESAMPLE) -> np.ndarray:
    """(T, d) -> (n, d) by linear interpolation over the normalised time [0, 1]."""
    seq = np.asarray(seq, dtype=np.float64)
    t = np.linspace(0.0, 1.0, len(seq))
    u = np.linspace(0.0, 1.0, n)
    if len(seq) == 1:
        return np.repeat(seq, n, axis=0)
    return np.stack([np.interp(u, t, seq[:, j]) for j in range(seq.shape[1])], axis=1)


def nearest_neighbour(train_x: np.ndarray, train_y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Labels of the nearest (Euclidean) training rows of each row of x."""
    d = ((x[:, None, :] - train_x[None, :, :]) ** 2).sum(axis=2)
    return np.asarray(train_y)[d.argmin(axis=1)]


def retina_nn(visual: list, grasp: np.ndarray, train: np.ndarray, rows: np.ndarray) -> dict:
    """Per perspective: recognition of ``rows`` by 1-NN on the raw retina sequences (each
    resampled to RESAMPLE frames and flattened) among the train rows of that perspective."""
    out = {}
    for p, deg in enumerate(PERSPECTIVES):
        T = np.array([resample(visual[i][p]).ravel() for i in train])
        X = np.array([resample(visual[i][p]).ravel() for i in rows])
        out[str(deg)] = float((nearest_neighbour(T, grasp[train], X) == grasp[rows]).mean())
    return out


def chance(grasp: np.ndarray, train: np.ndarray, rows: np.ndarray) -> float:
    """Expected accuracy of a guess drawn from the train split's grasp frequencies."""
    p_train = np.bincount(grasp[train], minlength=len(GRASPS)) / len(train)
    p_rows = np.bincount(grasp[rows], minlength=len(GRASPS)) / len(rows)
    return float((p_train * p_rows).sum())


# ---------------------------------------------------------------------------- one seed
def early_recognition(mind: Mind, ds: GraspDataset, c: Codes, rows: np.ndarray) -> dict:
    """Per held-out view: recognition and overlap of the mirror code after every step."""
    curve = {str(d): [] for d in PERSPECTIVES}
    ov_curve = {str(d): [] for d in PERSPECTIVES}
    half = {str(d): [] for d in PERSPECTIVES}
    stable = {str(d): [] for d in PERSPECTIVES}
    k = mind.f5.k
    for i in rows:
        g, own = int(c.grasp[i]), c.motor[i]
        for p, deg in enumerate(PERSPECTIVES):
            mind.stsp.reset()
            right, ov = [], []
            for r in ds.visual[i][p]:
                _, m = mind.mirror(mind.stsp.step(r))
                right.append(mind.readout.from_mirror(m)[0] == g)
                ov.append(np.intersect1d(m, own).size / k)
            right = np.array(right)
            T = len(right)
            at = [max(int(math.ceil(f * T)) - 1, 0) for f in FRACTIONS]
            curve[str(deg)].append(right[at].astype(float))
            ov_curve[str(deg)].append(np.array(ov)[at])
            half[str(deg)].append(float(right[max(int(math.ceil(0.5 * T)) - 1, 0)]))
            step = stable_step(right)
            stable[str(deg)].append(1.0 if step is None else step / T)  # never: all of it
    return {
        "stable_fraction": float(np.mean([v for d in stable.values() for v in d])),
        "stable_fraction_by": {d: float(np.mean(v)) for d, v in stable.items()},
        "never_stable": float(np.mean([v == 1.0 for d in stable.values() for v in d])),
        "at_half": {d: float(np.mean(v)) for d, v in half.items()},
        "curve": {d: np.mean(v, axis=0).tolist() for d, v in curve.items()},
        "overlap_curve": {d: np.mean(v, axis=0).tolist() for d, v in ov_curve.items()},
    }


def _two_phase(net_train: Callable, codes, rows1, rows2, P: dict) -> None:
    """BAL's schedule for a visual -> motor baseline: phase 1 on (self view, motor code)
    of ``rows1``, phase 2 on all (view, motor code) pairs of ``rows2``."""
    X1, Y1 = codes.pairs(rows1)
    net_train(Y1, X1, P["bal.phase1_epochs"])
    X2, Y2 = codes.pairs(rows2, tuple(range(len(PERSPECTIVES))))
    net_train(Y2, X2, P["bal.phase2_epochs"])


def _baseline_views(mind, codes, c, rows, forward) -> tuple[dict, dict]:
    rec, ov = {}, {}
    for p, deg in enumerate(PERSPECTIVES):
        out = forward(codes.Y[rows, p])
        rec[str(deg)], ov[str(deg)] = code_readout(mind, out, c.grasp[rows], c.motor[rows])
    return rec, ov


def study_seed(
    dataset: GraspDataset,
    P: dict,
    seed: int,
    *,
    angles: ViewSet | None = None,
    frozen: ViewSet | None = None,
    demonstrator: ViewSet | None = None,
    say: Callable[[str], None] = lambda m: None,
) -> dict:
    """Train one seed's run in memory and measure everything (module docstring)."""
    t0 = time.perf_counter()
    durations: dict[str, float] = {}
    seeds = _seeds(seed)
    ds = dataset.subset(_select_rows(dataset, P["split.successful_only"]))
    train, test = ds.split(P["split.test_fraction"], seeds["split"])
    if not len(test):
        raise StudyError("split.test_fraction: the study needs held-out instances")
    if P["encoding.retina_fit"] == "train":
        ds = refit_retina(ds, train)
    encoding = Encoding.from_dataset(ds)
    codes = level2(ds, train, P, seeds, False, say, durations)
    bal = level3(codes, ds, train, test, P, seeds, False, say, durations, keep_phase1=True)
    mind, _ = level4(codes, bal, ds, train, P, seeds, encoding, False, say, durations)
    c = Codes(mind, ds)
    res: dict[str, Any] = {"seed": int(seed), "train": int(len(train)), "heldout": int(len(test))}
    heldout: dict[str, dict] = {}
    overlap: dict[str, dict] = {}
    mm = mirror_measures(c, test)
    heldout["mirror"] = {str(d): mm[str(d)]["recognition"] for d in PERSPECTIVES}
    overlap["mirror"] = {str(d): mm[str(d)]["overlap"] for d in PERSPECTIVES}
    heldout["stsp_nn"] = stsp_nn_recognition(c, train, test, leave_one_out=False)
    heldout["retina_nn"] = retina_nn(ds.visual, c.grasp, train, test)
    heldout["chance"] = {str(d): chance(c.grasp, train, test) for d in PERSPECTIVES}

    t1 = time.perf_counter()
    say("study: backprop baseline")
    bp = BackpropNet(mind.stsp.n_units, P["bal.n_h"], mind.f5.n_units, BACKPROP_LAM, seeds["bal"])
    _two_phase(bp.train, codes, bal.rows1, bal.rows2, P)
    heldout["backprop"], overlap["backprop"] = _baseline_views(mind, codes, c, test, bp.forward)
    durations["backprop"] = time.perf_counter() - t1

    t1 = time.perf_counter()
    say(f"study: GeneRec baseline at lambda {', '.join(map(str, GENEREC_LAMS))}")
    X2, Y2 = codes.pairs(bal.rows2, tuple(range(len(PERSPECTIVES))))
    best = None
    tr_rec = {}
    for lam in GENEREC_LAMS:
        gr = GeneRec(mind.stsp.n_units, P["bal.n_h"], mind.f5.n_units, 1, lam, seeds["bal"],
                     settle_tol=GENEREC_SETTLE[0], settle_max=GENEREC_SETTLE[1])  # fmt: skip
        gr.train(Y2, X2, GENEREC_EPOCHS, progress=False, measure=False)
        rec_tr, _ = _baseline_views(mind, codes, c, train, lambda Y, gr=gr: gr.forward(Y)[0])
        tr_rec[str(lam)] = float(np.mean(list(rec_tr.values())))
        if best is None or tr_rec[str(lam)] > best[0]:
            best = (tr_rec[str(lam)], lam, gr)
    gr = best[2]
    heldout["generec"], overlap["generec"] = _baseline_views(
        mind, codes, c, test, lambda Y: gr.forward(Y)[0]
    )
    res["generec"] = {
        "lam": best[1],
        "train_recognition_by_lam": tr_rec,
        "epochs": GENEREC_EPOCHS,
        "settle": list(GENEREC_SETTLE),
    }
    durations["generec"] = time.perf_counter() - t1

    t1 = time.perf_counter()
    say("study: leave one perspective out")
    unseen: dict[str, float] = {}
    unseen_ov: dict[str, float] = {}
    for q, deg in enumerate(PERSPECTIVES):
        net = bal.phase1.select(bal.live)
        views = tuple(v for v in range(len(PERSPECTIVES)) if v != q)
        net.train(*codes.pairs(bal.rows2, views), P["bal.phase2_epochs"], progress=False,
                  measure=False)  # fmt: skip
        _, x_B = net.backward(codes.Y[test, q])
        unseen[str(deg)], unseen_ov[str(deg)] = code_readout(mind, x_B[0], c.grasp[test],
                                                             c.motor[test])  # fmt: skip
    durations["lopo"] = time.perf_counter() - t1
    res["unseen_lopo"] = unseen
    res["unseen_lopo_overlap"] = unseen_ov
    res["unseen_lopo_note"] = "0 deg is the self view of phase 1: never unseen"
    if angles is not None:
        res["angles"] = angles.evaluate(mind, c.stsp[train], c.grasp[train])
    if demonstrator is not None:
        res["demonstrator"] = demonstrator.evaluate(mind, c.stsp[train], c.grasp[train])

    t1 = time.perf_counter()
    res["early"] = early_recognition(mind, ds, c, test)
    durations["early"] = time.perf_counter() - t1
    res["stsa"] = _stsa_summary(c, test)
    t1 = time.perf_counter()
    res["stsa_variants"] = {}
    for name, change in STSA_VARIANTS.items():
        if all(P[k] == v for k, v in change.items()):
            continue  # the profile's own setting
        say(f"study: STSa with {name}")
        try:
            m2, _ = level4(codes, bal, ds, train, dict(P, **change), seeds, encoding, False,
                           say, {})  # fmt: skip
            res["stsa_variants"][name] = _stsa_summary(Codes(m2, ds), test)
        except FloatingPointError as exc:  # the unnormalised lateral weights can blow up
            res["stsa_variants"][name] = {"error": str(exc)}
    durations["stsa_variants"] = time.perf_counter() - t1
    e2 = bal.ev["phase2"]["train"]
    res["bal"] = {
        "live": bal.live,
        "phase1_instances": int(len(bal.rows1)),
        "phase2_instances": int(len(bal.rows2)),
        "phase2_pat_succ_B": float(np.mean(e2["pat_succ_B"])),
        "phase2_bit_succ_B": float(np.mean(e2["bit_succ_B"])),
        "phase2_mse_B": float(np.mean(e2["mse_B"])),
        "phase2_pat_succ_F": float(np.mean(e2["pat_succ_F"])),
    }
    res["prune_readings"] = {
        "train": int(len(train)),
        "thesis": int(len(prune_pairs(codes.motor, codes.visual, train))),
        "motor": int(len(prune_pairs(codes.motor, codes.visual, train, visual=False))),
    }
    res["heldout_by_method"] = heldout
    res["overlap_by_method"] = overlap
    if frozen is not None:
        res["final"] = frozen.evaluate(mind, c.stsp[train], c.grasp[train])
    durations["total"] = time.perf_counter() - t0
    res["durations_s"] = durations
    return res


def _stsa_summary(c: Codes, rows: np.ndarray) -> dict:
    sm = stsa_measures(c, rows)
    return {
        "one_winner_fraction": sm["winner_all_views_same"],
        "perspective_decodability": sm["perspective_accuracy"],
        "grasp_accuracy": sm["grasp_accuracy"],
    }


# ---------------------------------------------------------------------------- the study
def fingerprint(P: dict, dataset_sha: str, angles_sha: str | None) -> str:
    blob = json.dumps(
        {"v": STUDY_VERSION, "P": P, "data": dataset_sha, "angles": angles_sha},
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def aggregate(per_seed: list[dict], profile: str, P: dict, final: bool) -> dict:
    """study.json from the per-seed results."""
    degs = [str(d) for d in PERSPECTIVES]
    out: dict[str, Any] = {
        "profile": profile,
        "seeds": [r["seed"] for r in per_seed],
        "parameters": P,
        "interval": "mean and 95 % t-interval over seeds (mean +- t(0.975, n-1) s/sqrt(n))",
    }
    for m in METHODS:
        entry = {
            "heldout": {d: interval([r["heldout_by_method"][m][d] for r in per_seed]) for d in degs}
        }
        entry["heldout"]["all"] = interval(
            [np.mean([r["heldout_by_method"][m][d] for d in degs]) for r in per_seed]
        )
        if m in CODE_METHODS:
            entry["overlap"] = {
                d: interval([r["overlap_by_method"][m][d] for r in per_seed]) for d in degs
            }
        out[m] = entry
    out["generec"]["lam"] = [r["generec"]["lam"] for r in per_seed]
    unseen = {d: interval([r["unseen_lopo"][d] for r in per_seed]) for d in degs}
    unseen_ov = {d: interval([r["unseen_lopo_overlap"][d] for r in per_seed]) for d in degs}
    angles = [r["angles"] for r in per_seed if "angles" in r]
    for a in INTERMEDIATE:
        if angles and str(a) in angles[0]["mirror"]:
            unseen[str(a)] = interval([x["mirror"][str(a)] for x in angles])
            unseen_ov[str(a)] = interval([x["overlap"][str(a)] for x in angles])
    out["mirror"]["unseen"] = unseen
    out["unseen"] = unseen
    out["unseen_overlap"] = unseen_ov
    out["unseen_note"] = (
        "0, 90, 180, 270: leave one perspective out (phase 2 on the other three; 0 deg is "
        "phase 1's self view, never unseen); 45, 135, 225, 315: fresh grasps turned there"
    )
    if angles:
        out["angles"] = {
            "n": angles[0]["n"],
            **{
                kind: {a: interval([x[kind][a] for x in angles]) for a in angles[0][kind]}
                for kind in ("mirror", "overlap", "stsp_nn")
            },
        }
    demo = [r["demonstrator"] for r in per_seed if "demonstrator" in r]
    if demo and len(demo) == len(per_seed):
        out["demonstrator"] = {
            "n": demo[0]["n"],
            **{
                kind: {a: interval([x[kind][a] for x in demo]) for a in demo[0][kind]}
                for kind in ("mirror", "overlap", "stsp_nn")
            },
        }
        out["unseen_demonstrator"] = {
            str(a): out["demonstrator"]["mirror"][str(a)]
            for a in INTERMEDIATE
            if str(a) in out["demonstrator"]["mirror"]
        }
    early = [r["early"] for r in per_seed]
    out["early"] = {
        "stable_fraction": interval([e["stable_fraction"] for e in early]),
        "stable_fraction_by": {
            d: interval([e["stable_fraction_by"][d] for e in early]) for d in degs
        },
        "never_stable": interval([e["never_stable"] for e in early]),
        "at_half": {d: interval([e["at_half"][d] for e in early]) for d in degs},
        "fractions": list(FRACTIONS),
        "curve": {
            d: [interval([e["curve"][d][j] for e in early]) for j in range(len(FRACTIONS))]
            for d in degs
        },
        "overlap_curve": {
            d: [interval([e["overlap_curve"][d][j] for e in early]) for j in range(len(FRACTIONS))]
            for d in degs
        },
    }
    out["stsa"] = {
        k: interval([r["stsa"][k] for r in per_seed])
        for k in ("one_winner_fraction", "perspective_decodability", "grasp_accuracy")
    }
    out["stsa"]["perspective_chance"] = 1.0 / len(PERSPECTIVES)
    names = {n for r in per_seed for n in r.get("stsa_variants", {})}
    if names:
        out["stsa_variants"] = {}
        for n in sorted(names):
            got = [r["stsa_variants"].get(n, {}) for r in per_seed]
            out["stsa_variants"][n] = {k: interval([g.get(k) for g in got]) for k in STSA_KEYS}
            out["stsa_variants"][n]["errors"] = [g["error"] for g in got if "error" in g]
    out["bal"] = {
        k: interval([r["bal"][k] for r in per_seed])
        for k in (
            "phase1_instances",
            "phase2_instances",
            "phase2_pat_succ_B",
            "phase2_bit_succ_B",
            "phase2_mse_B",
            "phase2_pat_succ_F",
        )
    }
    if all("prune_readings" in r for r in per_seed):
        out["prune_readings"] = {
            k: interval([r["prune_readings"][k] for r in per_seed])
            for k in ("train", "thesis", "motor")
        }
    out["durations_s"] = interval([r["durations_s"]["total"] for r in per_seed])
    if final:
        fin = [r["final"] for r in per_seed]
        out["final"] = {
            "n": fin[0]["n"],
            **{
                kind: {a: interval([x[kind][a] for x in fin]) for a in fin[0][kind]}
                for kind in ("mirror", "overlap", "stsp_nn")
            },
        }
    return out


def run_study(
    dataset: GraspDataset,
    dataset_sha: str,
    profile: str,
    P: dict,
    seeds: list[int],
    out: Path,
    *,
    final: bool = False,
    angles: ViewSet | None = None,
    angles_sha: str | None = None,
    frozen: ViewSet | None = None,
    demonstrator: ViewSet | None = None,
    progress: bool = True,
    say: Callable[[str], None] = lambda m: None,
    report: bool = True,
) -> dict:
    """Run (or resume) the study into ``out``; returns study.json's content."""
    profiles.validate(P)
    if final and frozen is None:
        raise StudyError("--final: the frozen test set is needed")
    out = Path(out)
    (out / "seeds").mkdir(parents=True, exist_ok=True)
    fp = fingerprint(P, dataset_sha, angles_sha)
    results = []
    bar = tqdm(total=len(seeds), desc=f"study {profile}", unit="seed", disable=not progress)
    try:
        for s in seeds:
            path = out / "seeds" / f"seed_{int(s)}.json"
            if path.exists():
                saved = json.loads(path.read_text())
                if saved.get("fingerprint") != fp:
                    raise StudyError(
                        f"{path}: made with other settings or data (fingerprint "
                        f"{saved.get('fingerprint')} != {fp}); use another --out"
                    )
                missing = [
                    what
                    for what, key, wanted in (
                        ("the frozen test set", "final", final),
                        ("the demonstrator's views", "demonstrator", demonstrator is not None),
                    )
                    if wanted and key not in saved["result"]
                ]
                if not missing:
                    say(f"seed {s}: done before, skipped")
                    results.append(saved["result"])
                    bar.update(1)
                    continue
                say(f"seed {s}: retrained for {' and '.join(missing)}")
            say(f"seed {s}: training and measuring")
            r = study_seed(dataset, P, int(s), angles=angles, frozen=frozen if final else None,
                           demonstrator=demonstrator, say=say)  # fmt: skip
            atomic_write_json(path, {"fingerprint": fp, "profile": profile, "result": r})
            results.append(r)
            bar.update(1)
    finally:
        bar.close()
    study = aggregate(results, profile, P, final)
    study["dataset_sha256"] = dataset_sha
    study["fingerprint"] = fp
    atomic_write_json(out / "study.json", study)
    if report:
        write_study_report(study, out)
    return study


def ensure_view_set(
    path: Path, instances: int, seed: int, progress: bool, demonstrator: bool = False
) -> tuple[ViewSet, str]:
    """Load a view set, recording it first when missing (deterministic from its seed)."""
    path = Path(path)
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        record_view_set(path, instances, seed, progress=progress, demonstrator=demonstrator)
    return ViewSet.load(path), file_sha256(path)
