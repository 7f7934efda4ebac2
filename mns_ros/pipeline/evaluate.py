"""Measures of a trained run, on the train split and on the held-out instances.

``evaluate_run(rundir)`` recomputes everything that the shipped models determine - map
measures, code uniqueness, the live BAL net, mirror activity and its recognition, STSa
invariance - through the same inference path the live nodes use (mns_ros.pipeline.
inference), and takes the statistics over all trained BAL nets (which a run does not ship;
docs/MIND.md, "What training does") from the metrics.json that training wrote.

Measures (thesis 5.2, 5.3):
- msom: WD, entropy (bits), QE, TE over every step of the sequences, weights frozen (QE
  is the mean Euclidean distance of an input to its winner's *input* weights, the context
  part left out, as in Vanco and Farkas 2010); with the map's size, k and sequence code
  rule (``response``);
- codes: share of distinct k-WTA codes before any pruning (the thesis had 42 of 55 motor
  and 117 of 256 visual); ``stsp_nn_recognition``: per perspective, the grasp type of the
  training view with the most similar STSp code (train: leave one out) - how much grasp
  information the visual codes keep, before BAL;
- bal: per direction MSE, patSucc, bitSucc (each unit judged by the correct half of
  [0, 1]); phase 1 on the (motor, self-view) pairs, phase 2 on all (motor, view) pairs;
- mirror: per perspective, the B direction for an instance's view against the instance's
  own motor code (patSucc and bitSucc as in BAL; ``code_match``: the k-WTA mirror code
  equals the motor code; ``overlap``: shared active units / k), and ``recognition``: the
  share of views whose mirror code is read as the right grasp type (inference.Readout);
- stsa: grasp type and perspective decoded from STSa codes, winner invariance across the
  four views of an instance, and code overlaps (shared units / k) between views of one
  grasp type against views of different grasp types - also for the STSp codes (the
  view-dependent input) and the mirror codes, as baselines.
"""

from __future__ import annotations

import numpy as np

from ..body import GRASPS, PERSPECTIVES
from ..models.metrics import association_measures, perspective_invariance
from .inference import Mind, bits
from .rundir import RunDir

SPLITS = ("train", "heldout")


def stats(values) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    return {"mean": float(a.mean()), "std": float(a.std())}


def assoc_stats(ev: dict[str, np.ndarray]) -> dict:
    """BAL.evaluate output (per-net arrays) -> {"F": {"mse": {mean, std}, ...}, "B": ...}."""
    return {
        d: {m: stats(ev[f"{m}_{d}"]) for m in ("mse", "pat_succ", "bit_succ")} for d in ("F", "B")
    }


def assoc_values(ev: dict[str, np.ndarray], net: int = 0) -> dict:
    """One net's measures: {"F": {"mse", "pat_succ", "bit_succ"}, "B": ...}."""
    return {
        d: {m: float(ev[f"{m}_{d}"][net]) for m in ("mse", "pat_succ", "bit_succ")}
        for d in ("F", "B")
    }


class Codes:
    """Every code of a dataset through the inference path: motor (n, k), STSp (n, 4, k),
    mirror (n, 4, k) with x^B (n, 4, 144), STSa (n, 4, k) with winners (n, 4)."""

    def __init__(self, mind: Mind, ds):
        n = len(ds)
        self.mind = mind
        self.grasp = ds.grasp.astype(np.int64)
        self.motor = mind.f5.encode_all(ds.motor)
        self.stsp = np.array(
            [[mind.stsp.encode(v[p]) for p in range(len(PERSPECTIVES))] for v in ds.visual],
            dtype=np.int64,
        ).reshape(n, len(PERSPECTIVES), -1)
        self.x_B = np.empty((n, len(PERSPECTIVES), mind.f5.n_units))
        self.mirror = np.empty((n, len(PERSPECTIVES), mind.f5.k), dtype=np.int64)
        self.stsa = np.empty((n, len(PERSPECTIVES), mind.k_stsa), dtype=np.int64)
        self.stsa_winner = np.empty((n, len(PERSPECTIVES)), dtype=np.int64)
        for i in range(n):
            for p in range(len(PERSPECTIVES)):
                self.x_B[i, p], self.mirror[i, p] = mind.mirror(self.stsp[i, p])
                a, self.stsa[i, p] = mind.stsa(self.stsp[i, p], self.mirror[i, p])
                self.stsa_winner[i, p] = int(np.argmax(a))

    def motor_bits(self, rows) -> np.ndarray:
        return np.array([bits(c, self.mind.f5.n_units) for c in self.motor[rows]]).reshape(
            len(rows), -1
        )

    def stsp_bits(self, rows, p: int | None = None) -> np.ndarray:
        codes = self.stsp[rows] if p is None else self.stsp[rows, p]
        flat = codes.reshape(-1, codes.shape[-1])
        return np.array([bits(c, self.mind.stsp.n_units) for c in flat]).reshape(len(flat), -1)


def unique_fraction(codes: np.ndarray) -> float:
    """Share of distinct codes among the rows of ``codes`` (n, k)."""
    flat = codes.reshape(-1, codes.shape[-1])
    return float(len(np.unique(flat, axis=0)) / len(flat)) if len(flat) else float("nan")


def _overlaps(codes: np.ndarray, grasp: np.ndarray, n_units: int, k: int) -> dict[str, float]:
    """Mean shared units / k between code pairs (codes (n, 4, k)): views of one grasp type
    from another perspective, views of one type from the same perspective (other
    instances), and views of different types; ``contrast`` = first / last."""
    n, V, _ = codes.shape
    if n == 0:
        return {}
    B = np.zeros((n * V, n_units))
    np.put_along_axis(B, codes.reshape(n * V, -1), 1.0, axis=1)
    O = B @ B.T / k
    g = np.repeat(grasp, V)
    p = np.tile(np.arange(V), n)
    inst = np.repeat(np.arange(n), V)
    same_g = g[:, None] == g[None, :]
    same_p = p[:, None] == p[None, :]
    same_i = inst[:, None] == inst[None, :]
    out = {}
    for name, mask in (
        ("same_grasp_other_perspective", same_g & ~same_p),
        ("same_grasp_same_perspective", same_g & same_p & ~same_i),
        ("same_instance_other_perspective", same_i & ~same_p),
        ("other_grasp", ~same_g),
    ):
        out[name] = float(O[mask].mean()) if mask.any() else float("nan")
    og = out["other_grasp"]
    out["contrast"] = float(out["same_grasp_other_perspective"] / og) if og > 0 else float("inf")
    return out


def stsp_nn_recognition(c: Codes, train: np.ndarray, rows: np.ndarray, leave_one_out: bool) -> dict:
    """A diagnostic beside the mirror read-out: per perspective, the share of views whose
    STSp code shares the most units with a training view of the right grasp type (same
    perspective; ``leave_one_out``: an instance is not its own neighbour). It bounds what
    any read-out after STSp can do with codes this similar, BAL's mirror included."""
    out = {}
    if not len(rows) or not len(train):
        return out
    n_units = c.mind.stsp.n_units
    for p, deg in enumerate(PERSPECTIVES):
        A = np.zeros((len(rows), n_units))
        T = np.zeros((len(train), n_units))
        np.put_along_axis(A, c.stsp[rows, p], 1.0, axis=1)
        np.put_along_axis(T, c.stsp[train, p], 1.0, axis=1)
        O = A @ T.T
        if leave_one_out:
            O[rows[:, None] == train[None, :]] = -1.0
        out[str(deg)] = float((c.grasp[train][O.argmax(axis=1)] == c.grasp[rows]).mean())
    return out


def _json_float(x: float):
    return None if not np.isfinite(x) else float(x)


def mirror_measures(c: Codes, rows: np.ndarray) -> dict:
    """Per perspective (and "all"): pat_succ, bit_succ, code_match, overlap, recognition,
    and the grasp confusion matrix (rows: true type, columns: recognised)."""
    mind = c.mind
    out = {}
    if len(rows) == 0:
        return out
    X = c.motor_bits(rows)
    conf_all = np.zeros((len(GRASPS), len(GRASPS)), dtype=int)
    acc = {k: [] for k in ("pat", "bit", "match", "overlap", "rec")}
    for p, deg in enumerate(PERSPECTIVES):
        m = association_measures(c.x_B[rows, p], X)
        match = np.all(c.mirror[rows, p] == c.motor[rows], axis=1)
        ov = (
            np.array([np.intersect1d(a, b).size for a, b in zip(c.mirror[rows, p], c.motor[rows])])
            / mind.f5.k
        )
        rec = np.array([mind.readout.from_mirror(a)[0] for a in c.mirror[rows, p]])
        conf = np.zeros_like(conf_all)
        np.add.at(conf, (c.grasp[rows], rec), 1)
        conf_all += conf
        correct = (c.x_B[rows, p] > 0.5) == (X > 0.5)
        acc["pat"].append(correct.all(axis=1))
        acc["bit"].append(correct.mean(axis=1))
        acc["match"].append(match)
        acc["overlap"].append(ov)
        acc["rec"].append(rec == c.grasp[rows])
        out[str(deg)] = {
            "pat_succ": float(m["pat_succ"]),
            "bit_succ": float(m["bit_succ"]),
            "mse": float(m["mse"]),
            "code_match": float(match.mean()),
            "overlap": float(ov.mean()),
            "recognition": float((rec == c.grasp[rows]).mean()),
            "n": int(len(rows)),
            "confusion": conf.tolist(),
        }
    out["all"] = {
        "pat_succ": float(np.concatenate(acc["pat"]).mean()),
        "bit_succ": float(np.concatenate(acc["bit"]).mean()),
        "code_match": float(np.concatenate(acc["match"]).mean()),
        "overlap": float(np.concatenate(acc["overlap"]).mean()),
        "recognition": float(np.concatenate(acc["rec"]).mean()),
        "n": int(len(rows) * len(PERSPECTIVES)),
        "confusion": conf_all.tolist(),
    }
    return out


def stsa_measures(c: Codes, rows: np.ndarray) -> dict:
    mind = c.mind
    if len(rows) == 0:
        return {}
    g = c.grasp[rows]
    grasp_rec = np.array([[mind.readout.from_stsa(a)[0] for a in inst] for inst in c.stsa[rows]])
    persp_rec = np.array(
        [[mind.readout.perspective_from_stsa(a)[0] for a in inst] for inst in c.stsa[rows]]
    )
    inv = perspective_invariance(c.stsa_winner[rows])
    return {
        "grasp_accuracy": float((grasp_rec == g[:, None]).mean()),
        "grasp_accuracy_by_perspective": {
            str(d): float((grasp_rec[:, p] == g).mean()) for p, d in enumerate(PERSPECTIVES)
        },
        "perspective_accuracy": float((persp_rec == np.arange(len(PERSPECTIVES))[None, :]).mean()),
        "perspective_chance": 1.0 / len(PERSPECTIVES),
        "winner_all_views_same": inv["all_same"],
        "winner_view_pairs_same": inv["pairwise"],
        "distinct_winners": int(np.unique(c.stsa_winner[rows]).size),
        "overlap": {
            k: _json_float(v)
            for k, v in _overlaps(c.stsa[rows], g, mind.stsa_map.n_units, mind.k_stsa).items()
        },
        "overlap_stsp": {
            k: _json_float(v)
            for k, v in _overlaps(c.stsp[rows], g, mind.stsp.n_units, mind.stsp.k).items()
        },
        "overlap_mirror": {
            k: _json_float(v)
            for k, v in _overlaps(c.mirror[rows], g, mind.f5.n_units, mind.f5.k).items()
        },
    }


def evaluate_mind(
    mind: Mind, ds, train: np.ndarray, test: np.ndarray, codes: Codes | None = None
) -> dict:
    """Every measure the shipped models determine (see the module docstring)."""
    c = codes if codes is not None else Codes(mind, ds)
    out: dict = {"msom": {}, "codes": {}, "bal": {"live": {}}, "mirror": {}, "stsa": {}}
    splits = {"train": train, "heldout": test}
    for area, coder, seqs in (
        ("F5", mind.f5, lambda r: [ds.motor[i] for i in r]),
        (
            "STSp",
            mind.stsp,
            lambda r: [ds.visual[i][p] for i in r for p in range(len(PERSPECTIVES))],
        ),
    ):
        entry = coder.msom.measures(seqs(train))
        entry.update(
            {
                "rows": coder.msom.rows,
                "cols": coder.msom.cols,
                "k": coder.k,
                "response": coder.response,
            }
        )
        if len(test):
            entry["heldout"] = coder.msom.measures(seqs(test))
        out["msom"][area] = entry
    for name, rows in (("train", train), ("heldout", test), ("all", np.concatenate([train, test]))):
        d = {
            "unique_motor_fraction": unique_fraction(c.motor[rows]),
            "unique_visual_fraction": unique_fraction(c.stsp[rows]),
            "motor_codes": int(len(rows)),
            "visual_codes": int(len(rows) * len(PERSPECTIVES)),
        }
        if name != "all":
            d["stsp_nn_recognition"] = stsp_nn_recognition(
                c, train, rows, leave_one_out=name == "train"
            )
        if name == "train":
            out["codes"].update(d)
        elif len(rows):
            out["codes"][name] = d
    for name, rows in splits.items():
        if not len(rows):
            continue
        X = c.motor_bits(rows)
        X2 = np.repeat(X, len(PERSPECTIVES), axis=0)
        out["bal"]["live"][name] = {
            "phase1_pairs": assoc_values(mind.pf.evaluate(X, c.stsp_bits(rows, 0))),
            "phase2_pairs": assoc_values(mind.pf.evaluate(X2, c.stsp_bits(rows))),
        }
        out["mirror"][name] = mirror_measures(c, rows)
        out["stsa"][name] = stsa_measures(c, rows)
    out["mirror"]["binarisation"] = (
        f"k-WTA of x^B, k = {mind.f5.k} (pat_succ/bit_succ: x^B against the motor code by the "
        "correct half of [0, 1])"
    )
    out["mirror"]["readout"] = (
        "grasp type of the training motor code sharing the most active units with the mirror code"
    )
    out["stsa"]["motor_input"] = mind.stsa_motor if mind.stsa_uses_motor else "none"
    out["stsa"]["motor_weight"] = mind.stsa_motor_weight
    out["stsa"]["readout"] = (
        "argmax of the summed training grasp histograms of the active STSa units"
    )
    return out


def evaluate_run(rd: RunDir) -> dict:
    """Recompute a run's measures from its files and merge the training-time statistics
    over all BAL nets from its metrics.json."""
    rd.validate()
    train, test = rd.split()
    fresh = evaluate_mind(rd.mind(), rd.dataset(), train, test)
    saved = rd.metrics()
    out = {"run": saved.get("run", {})}
    out.update(fresh)
    nets = saved.get("bal", {})
    out["bal"] = {k: v for k, v in nets.items() if k != "live"}
    out["bal"]["live"] = fresh["bal"]["live"]
    if "nets" in saved.get("mirror", {}):
        out["mirror"]["nets"] = saved["mirror"]["nets"]
    return out
