"""Levels 2-4 of the model, offline (thesis 5.1.2-5.1.5, 5.3): from a grasp dataset to a
run directory the live nodes load.

1. Held-out split: per grasp type a seeded share of the instances is set aside before
   any map is trained (thesis: none; BAL was judged on its training data only).
2. F5 MSOM on the motor sequences, STSp MSOM on the visual sequences of all four
   perspectives (Table 5.1), of the train instances; k-WTA codes (Table 5.2).
3. BAL, ``bal.nets`` nets at once: phase 1 on (motor code, self-view code) pairs, then
   phase 2 continues on (motor code, view code) for all four views (1:4), as in 5.3.2.
   The live net is the best of them on the train set (phase-2 patSucc B, then bitSucc B,
   then MSE B, then the F direction); the statistics over all nets go to metrics.json.
4. STSa on [STSp code, F5 code] of every train view; the F5 part is the live net's
   mirror code of that view (``stsa.motor = mirror``, what the map receives when the robot
   watches), the robot's own motor code (``motor``), or left out (``none``, the control).
5. Read-out (training motor codes; STSa unit histograms), files, metrics, report.

Sub-seeds for the split and every model come from one seed (numpy SeedSequence), so a
seed reproduces a run exactly.
"""

from __future__ import annotations

import os
import platform
import shlex
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from .. import __version__
from ..body import GRASPS, PERSPECTIVES
from ..data.dataset import GraspDataset, to_unit
from ..files import atomic_write_json, atomic_write_text, file_sha256
from ..models.bal import BAL
from ..models.io import save_npz
from ..models.kwta import kwta_indices
from ..models.metrics import association_measures
from ..models.msom import MSOM
from ..models.som import STSa
from . import profiles
from .evaluate import Codes, assoc_stats, evaluate_mind, stats
from .inference import AreaCoder, Encoding, Mind, Readout, bits
from .report import write_report
from .rundir import CURVES_KIND, CURVES_VERSION, FILES, FORMAT_VERSION, RunDir

SELECTION = (
    "best on the train set: grasp type recognised from the mirror code of every train view "
    "(instances pruned away from BAL's pairs included), then phase-2 patSucc B, bitSucc B, MSE B, "
    "patSucc F, bitSucc F, MSE F"
)


class TrainError(ValueError):
    """Training cannot start or go on with the given input (the message says why)."""


def _seeds(seed: int) -> dict[str, int]:
    names = ("split", "f5", "stsp", "bal", "stsa")
    children = np.random.SeedSequence(int(seed)).spawn(len(names))
    return {n: int(c.generate_state(1, dtype=np.uint32)[0]) for n, c in zip(names, children)}


def prepare_out(out: Path, force: bool) -> None:
    """Create the run directory; an existing non-empty one only with ``force``, and then
    only the files a run consists of are removed (never anything else of the user's)."""
    if out.exists() and not out.is_dir():
        raise TrainError(f"--out {out}: exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise TrainError(
                f"--out {out}: directory exists and is not empty (use --force to replace a run)"
            )
        if not (out / "run.json").exists():
            raise TrainError(
                f"--out {out}: not empty and not a run directory; refusing to overwrite it"
            )
        for name in FILES:
            (out / name).unlink(missing_ok=True)
        for sub in ("report", "level1"):
            shutil.rmtree(out / sub, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)


_PRODUCTS = ("report", "level1")  # sub-directories a run consists of


@contextmanager
def run_dir_for(out: Path, force: bool) -> Iterator[Path]:
    """The directory to train a run for ``out`` into. A new or empty ``out`` is itself;
    an existing run with ``force`` stays whole while a new one is trained into a hidden
    sibling, which replaces it only when the block ends without an error (a failed or
    interrupted training leaves the old run as it was)."""
    out = Path(out)
    if not (force and out.is_dir() and any(out.iterdir())):
        new = not out.exists()
        prepare_out(out, force)
        try:
            yield out
        except BaseException:
            if new and not any(out.iterdir()):
                out.rmdir()
            raise
        return
    if not (out / "run.json").exists():
        raise TrainError(
            f"--out {out}: not empty and not a run directory; refusing to overwrite it"
        )
    work = out.with_name(f".{out.name}.new-{os.getpid()}")
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        yield work
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    _swap_in(work, out)


def _swap_in(work: Path, out: Path) -> None:
    """``work`` becomes ``out``: the old run's own files go, anything else of the user's
    in it moves over; paths run.json names inside ``work`` are made ``out``'s."""
    for entry in out.iterdir():
        if entry.name not in FILES and entry.name not in _PRODUCTS:
            if not (work / entry.name).exists():
                entry.rename(work / entry.name)
    manifest = work / "run.json"
    if manifest.exists():
        text = manifest.read_text()
        atomic_write_text(manifest, text.replace(str(work.resolve()), str(out.resolve())))
    old = out.with_name(f".{out.name}.old-{os.getpid()}")
    out.rename(old)
    work.rename(out)
    shutil.rmtree(old, ignore_errors=True)


def _select_rows(ds: GraspDataset, successful_only: bool) -> np.ndarray:
    rows = np.flatnonzero(ds.success) if successful_only else np.arange(len(ds))
    for g, name in enumerate(GRASPS):
        n = int((ds.grasp[rows] == g).sum())
        if n < 2:
            what = "successful " if successful_only else ""
            raise TrainError(
                f"dataset: {n} {what}instance(s) of the {name} grasp; levels 2-4 need at "
                f"least 2 of every grasp type (one to train on, one to hold out)"
            )
    return rows


def refit_retina(ds: GraspDataset, rows: np.ndarray) -> GraspDataset:
    """``encoding.retina_fit = train``: the dataset with its retina range refitted on the
    rows ``rows`` only (the train split; camera.retina_range, as the dataset's own) and
    every visual sequence re-mapped to [-1, 1] with it (held-out values outside it
    clipped, as the live nodes clip)."""
    from ..sim import camera  # noqa: PLC0415 - sim.camera loads MuJoCo

    lo, hi = ds.retina_range[:, 0], ds.retina_range[:, 1]
    raw = [lo + (np.asarray(v, dtype=np.float64) + 1.0) * 0.5 * (hi - lo) for v in ds.visual]
    rr = camera.retina_range(np.concatenate([raw[i].reshape(-1, lo.size) for i in rows]))
    out = ds.subset(np.arange(len(ds)))
    out.visual = [to_unit(r, rr) for r in raw]
    out.retina_range = rr
    out.meta = dict(out.meta, retina_fit="train split only")
    return out


MEASURES = ("mse_F", "mse_B", "pat_succ_F", "pat_succ_B", "bit_succ_F", "bit_succ_B")


def train_bal_measured(bal: BAL, X, Y, epochs: int, every: int, progress: bool, desc: str) -> dict:
    """Train ``epochs`` epochs, measuring every net on (X, Y) before training and after
    every ``every`` epochs (and the last). Measuring after each epoch would cost about 70 %
    more time for the same curves. Returns {"epoch": (M,), measure: (M, n_nets)}."""
    rows = [bal.evaluate(X, Y)]
    at = [bal.epochs_trained]
    bar = None
    if progress:
        bar = tqdm(total=epochs, desc=desc, unit="epoch", leave=False, dynamic_ncols=True)
    done = 0
    try:
        while done < epochs:
            e = min(every, epochs - done)
            bal.train(X, Y, e, progress=False, measure=False)
            done += e
            rows.append(bal.evaluate(X, Y))
            at.append(bal.epochs_trained)
            if bar is not None:
                bar.update(e)
                bar.set_postfix(
                    patF=f"{rows[-1]['pat_succ_F'].mean():.3f}",
                    patB=f"{rows[-1]['pat_succ_B'].mean():.3f}",
                )
    finally:
        if bar is not None:
            bar.close()
    out = {"epoch": np.array(at)}
    for n in MEASURES:
        out[n] = np.array([r[n] for r in rows])
    return out


def _curve_stats(hist: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    out = {}
    for n in MEASURES:
        a = hist[n]
        out[f"{n}_mean"] = a.mean(axis=1)
        out[f"{n}_std"] = a.std(axis=1)
        out[f"{n}_min"] = a.min(axis=1)
        out[f"{n}_max"] = a.max(axis=1)
    return out


def _converged(hist: dict[str, np.ndarray]) -> dict:
    """Share of nets with patSucc 1 in both directions at the end, and the first measured
    epoch at which each of them got there."""
    ok = (hist["pat_succ_F"] == 1.0) & (hist["pat_succ_B"] == 1.0)
    final = ok[-1]
    first = np.array([hist["epoch"][np.argmax(ok[:, n])] for n in np.flatnonzero(final)])
    return {"fraction": float(final.mean()), "epoch": stats(first) if len(first) else None}


def prune_pairs(
    motor_codes: np.ndarray, visual_codes: np.ndarray, rows: np.ndarray, visual: bool = True
) -> np.ndarray:
    """The thesis's disambiguation (5.3.1), a named option: keep the first instance of
    every distinct motor code, then (``visual``) drop instances any of whose view codes
    repeats a code already kept. ``visual=False`` is the other reading of the thesis (only
    duplicate motor codes removed; identical visual codes of different motor codes stay,
    which makes the B direction ambiguous). Returns the kept rows (a subset of ``rows``,
    in order)."""
    seen_m, seen_v, keep = set(), set(), []
    for i in rows:
        m = tuple(motor_codes[i])
        v = [tuple(c) for c in visual_codes[i]]
        if m in seen_m:
            continue
        if visual and (any(c in seen_v for c in v) or len(set(v)) < len(v)):
            continue
        seen_m.add(m)
        seen_v.update(v)
        keep.append(i)
    return np.array(keep, dtype=np.int64)


def recognition_per_net(
    bal: BAL, Y: np.ndarray, truth: np.ndarray, readout: Readout, k: int
) -> np.ndarray:
    """(n_nets,) share of the visual codes Y (P, n_y) whose mirror code (k-WTA of each
    net's x^B) the read-out assigns to the grasp type ``truth`` (P,)."""
    _, x_B = bal.backward(Y)
    mirror = kwta_indices(-x_B, k)
    rec = np.array([[readout.from_mirror(a)[0] for a in net] for net in mirror])
    return (rec == np.asarray(truth)[None, :]).mean(axis=1)


def _mirror_over_nets(bal: BAL, codes: Codes, rows: np.ndarray, readout: Readout, k: int) -> dict:
    """Per perspective, mean and std over all nets of the held-out (or train) mirror
    measures (the live net's are in metrics.mirror)."""
    out = {}
    if not len(rows):
        return out
    X = codes.motor_bits(rows)
    g = codes.grasp[rows]
    for p, deg in enumerate(PERSPECTIVES):
        _, x_B = bal.backward(codes.stsp_bits(rows, p))  # (nets, P, 144)
        m = association_measures(x_B, X)
        rec = recognition_per_net(bal, codes.stsp_bits(rows, p), g, readout, k)
        out[str(deg)] = {
            "pat_succ": stats(m["pat_succ"]),
            "bit_succ": stats(m["bit_succ"]),
            "recognition": stats(rec),
        }
    return out


@dataclass
class Level2:
    """The trained maps and their codes of every instance (``motor`` (n, k), ``visual``
    (n, 4, k)) and the same as bit vectors (``X`` (n, F5 units), ``Y`` (n, 4, STSp units))."""

    f5: AreaCoder
    stsp: AreaCoder
    histories: dict[str, list]
    motor: np.ndarray
    visual: np.ndarray
    X: np.ndarray
    Y: np.ndarray

    def pairs(self, rows: np.ndarray, views: tuple[int, ...] | None = None):
        """BAL's (motor, visual) pairs of ``rows``: the self view only (``views`` None,
        phase 1), else every one of ``views`` (indices into PERSPECTIVES) per instance."""
        if views is None:
            return self.X[rows], self.Y[rows, 0]
        v = list(views)
        return np.repeat(self.X[rows], len(v), axis=0), self.Y[rows][:, v].reshape(
            -1, self.Y.shape[2]
        )


def level2(
    ds: GraspDataset,
    train: np.ndarray,
    P: dict,
    seeds: dict,
    progress: bool,
    say: Callable[[str], None],
    durations: dict,
) -> Level2:
    """F5 MSOM on the train instances' motor sequences, STSp MSOM on their visual
    sequences of all four perspectives (Table 5.1); k-WTA codes of every instance."""
    maps, histories = {}, {}
    views = range(len(PERSPECTIVES))
    for area, key, data in (
        ("F5", "f5", [ds.motor[i] for i in train]),
        ("STSp", "stsp", [ds.visual[i][p] for i in train for p in views]),
    ):
        t0 = time.perf_counter()
        say(
            f"level 2: {area} MSOM {P[key + '.rows']}x{P[key + '.cols']} on {len(data)} "
            f"sequences, {P[key + '.epochs']} epochs"
        )
        m = MSOM(
            P[key + ".rows"],
            P[key + ".cols"],
            data[0].shape[1],
            alpha=P[key + ".alpha"],
            beta=P[key + ".beta"],
            gamma=P[key + ".gamma"],
            sigma_start=P[key + ".sigma_start"],
            sigma_end=P[key + ".sigma_end"],
            seed=seeds[key],
        )
        histories[area] = m.train(data, P[key + ".epochs"], progress=progress)
        maps[area] = m
        durations[f"msom_{key}"] = time.perf_counter() - t0
    f5 = AreaCoder(maps["F5"], P["f5.k"], "F5", P["f5.response"])
    stsp = AreaCoder(maps["STSp"], P["stsp.k"], "STSp", P["stsp.response"])
    t0 = time.perf_counter()
    motor = f5.encode_all(ds.motor)
    visual = np.array([[stsp.encode(v[p]) for p in views] for v in ds.visual])
    X = np.array([bits(c, f5.n_units) for c in motor])
    Y = np.array([[bits(c, stsp.n_units) for c in inst] for inst in visual])
    durations["codes"] = time.perf_counter() - t0
    return Level2(f5, stsp, histories, motor, visual, X, Y)


@dataclass
class Level3:
    """BAL: every net trained (``bal``), the live one (``pf``, index ``live``), the learning
    curves of both phases, the evaluations, which train rows each phase used."""

    bal: BAL
    pf: BAL
    live: int
    h1: dict
    h2: dict
    ev: dict
    phase1_match: dict
    rec_train: np.ndarray
    rows1: np.ndarray
    rows2: np.ndarray
    views2: tuple[int, ...]
    phase1: BAL | None = None  # every net as after phase 1 (with ``keep_phase1``)


def level3(
    codes: Level2,
    ds: GraspDataset,
    train: np.ndarray,
    test: np.ndarray,
    P: dict,
    seeds: dict,
    progress: bool,
    say: Callable[[str], None],
    durations: dict,
    views2: tuple[int, ...] | None = None,
    keep_phase1: bool = False,
) -> Level3:
    """BAL, ``bal.nets`` nets at once (5.3.2): phase 1 on (motor code, self-view code)
    pairs, then phase 2 continues on (motor code, view code) pairs of ``views2`` (default:
    all four perspectives, 1:4). The live net is the best on the train set (SELECTION)."""
    t0 = time.perf_counter()
    views2 = tuple(range(len(PERSPECTIVES))) if views2 is None else tuple(views2)
    f5, stsp = codes.f5, codes.stsp
    bal = BAL(
        f5.n_units,
        P["bal.n_h"],
        stsp.n_units,
        n_nets=P["bal.nets"],
        lam=P["bal.lam"],
        seed=seeds["bal"],
        init=P["bal.init"],
    )
    prune = P["bal.prune"]
    if prune == "none":
        rows1 = train
    else:
        rows1 = prune_pairs(codes.motor, codes.visual, train, visual=prune != "motor")
    rows2 = rows1 if prune in ("thesis", "motor") else train
    if prune != "none":
        which = "1" if prune == "phase1" else "1 and 2"
        say(
            f"level 3: pruning as in thesis 5.3.1 keeps {len(rows1)} of {len(train)} train "
            f"instances for phase {which}"
        )
    X1, Y1 = codes.pairs(rows1)
    say(
        f"level 3: BAL {bal.n_x}-{bal.n_h}-{bal.n_y} x{bal.n_nets} nets, phase 1 on {len(X1)} "
        f"(motor, self-view) pairs, {P['bal.phase1_epochs']} epochs"
    )
    h1 = train_bal_measured(
        bal, X1, Y1, P["bal.phase1_epochs"], P["bal.measure_every"], progress, "BAL phase 1"
    )
    ev = {"phase1": {"train": bal.evaluate(X1, Y1)}}
    if len(test):
        ev["phase1"]["heldout"] = bal.evaluate(*codes.pairs(test))
    phase1_match = {"yF": bal.forward(X1)[1] > 0.5, "xB": bal.backward(Y1)[1] > 0.5}
    phase1 = bal.select(np.arange(bal.n_nets)) if keep_phase1 else None
    X2, Y2 = codes.pairs(rows2, views2)
    say(
        f"level 3: BAL phase 2 on {len(X2)} (motor, view) pairs (1:{len(views2)}), "
        f"{P['bal.phase2_epochs']} epochs"
    )
    h2 = train_bal_measured(
        bal, X2, Y2, P["bal.phase2_epochs"], P["bal.measure_every"], progress, "BAL phase 2"
    )
    ev["phase2"] = {"train": bal.evaluate(X2, Y2), "self_view": bal.evaluate(X1, Y1)}
    if len(test):
        ev["phase2"]["heldout"] = bal.evaluate(*codes.pairs(test, views2))
    e2 = ev["phase2"]["train"]
    motor_readout = Readout(
        codes.X[train].astype(np.uint8),
        ds.grasp[train],
        np.zeros((1, len(GRASPS))),
        np.zeros((1, len(PERSPECTIVES))),
    )
    Ytrain = codes.Y[train][:, list(views2)].reshape(-1, stsp.n_units)
    rec_train = recognition_per_net(
        bal, Ytrain, np.repeat(ds.grasp[train], len(views2)), motor_readout, f5.k
    )
    order = np.lexsort(
        (
            e2["mse_F"],
            -e2["bit_succ_F"],
            -e2["pat_succ_F"],
            e2["mse_B"],
            -e2["bit_succ_B"],
            -e2["pat_succ_B"],
            -rec_train,
        )
    )
    live = int(order[0])
    pf = bal.select(live)
    pf.meta = {
        "selected_from": live,
        "nets_trained": bal.n_nets,
        "selection": SELECTION,
        "k_x": f5.k,
        "k_y": stsp.k,
        "phase1_epochs": P["bal.phase1_epochs"],
        "phase2_epochs": P["bal.phase2_epochs"],
    }
    durations["bal"] = time.perf_counter() - t0
    say(
        f"level 3: live net {live} (train: recognition {rec_train[live]:.3f}, phase-2 patSucc B "
        f"{e2['pat_succ_B'][live]:.3f}, F {e2['pat_succ_F'][live]:.3f})"
    )
    return Level3(bal, pf, live, h1, h2, ev, phase1_match, rec_train, rows1, rows2, views2, phase1)


def level4(
    codes: Level2,
    bal: Level3,
    ds: GraspDataset,
    train: np.ndarray,
    P: dict,
    seeds: dict,
    encoding: Encoding,
    progress: bool,
    say: Callable[[str], None],
    durations: dict,
) -> tuple[Mind, list]:
    """STSa on [STSp code, F5 code] of every train view: the F5 part is the live net's
    mirror code of that view (``stsa.motor = mirror``, what the map receives when the robot
    watches), the robot's own motor code (``motor``), or left out (``none``). Then the
    read-out (training motor codes; STSa unit histograms). Returns the whole Mind and the
    STSa map's training history."""
    t0 = time.perf_counter()
    f5, stsp = codes.f5, codes.stsp
    motor_in = P["stsa.motor"]
    dim = stsp.n_units + (f5.n_units if motor_in != "none" else 0)
    stsa = STSa(
        P["stsa.rows"],
        P["stsa.cols"],
        dim,
        alpha=P["stsa.alpha"],
        alpha_lat=P["stsa.alpha_lat"],
        lam=P["stsa.lam"],
        sigma_start=P["stsa.sigma_start"],
        sigma_end=P["stsa.sigma_end"],
        a_b=P["stsa.a_b"],
        normalize=P["stsa.normalize"],
        seed=seeds["stsa"],
        alpha_end=None if P["stsa.alpha_end"] == P["stsa.alpha"] else P["stsa.alpha_end"],
    )
    stsa.meta = {"k": P["stsa.k"], "motor": motor_in, "motor_weight": P["stsa.motor_weight"]}
    # the read-out comes last: it counts what the trained STSa map does with each view
    mind = Mind(
        f5, stsp, bal.pf, stsa, P["stsa.k"], None, encoding, motor_in, P["stsa.motor_weight"]
    )
    views = range(len(PERSPECTIVES))
    inputs = []
    for i in train:
        for p in views:
            f5_part = mind.mirror(codes.visual[i, p])[1] if motor_in == "mirror" else codes.motor[i]
            inputs.append(mind.stsa_input(codes.visual[i, p], f5_part))
    say(
        f"level 4: STSa {stsa.rows}x{stsa.cols} on {len(inputs)} views (F5 input: {motor_in}), "
        f"{P['stsa.epochs']} epochs"
    )
    history = stsa.train(np.array(inputs), P["stsa.epochs"], progress=progress)
    durations["stsa"] = time.perf_counter() - t0
    g_hits = np.zeros((stsa.n_units, len(GRASPS)))
    p_hits = np.zeros((stsa.n_units, len(PERSPECTIVES)))
    for i in train:
        for p in views:
            _, code = mind.stsa(codes.visual[i, p], mind.mirror(codes.visual[i, p])[1])
            g_hits[code, ds.grasp[i]] += 1
            p_hits[code, p] += 1
    mind.set_readout(Readout(codes.X[train].astype(np.uint8), ds.grasp[train], g_hits, p_hits))
    return mind, history


def write_models(
    out: Path, mind: Mind, codes: Level2, bal: Level3, stsa_history: list, train: np.ndarray
) -> None:
    """One file per model, and the learning curves (curves.npz)."""
    f5, stsp = codes.f5, codes.stsp
    f5.msom.save(out / "f5_msom.npz", meta={"area": "F5", "k": f5.k, "response": f5.response})
    stsp.msom.save(
        out / "stsp_msom.npz", meta={"area": "STSp", "k": stsp.k, "response": stsp.response}
    )
    bal.pf.save(out / "pf_bal.npz")
    mind.stsa_map.save(out / "stsa_som.npz")
    mind.readout.save(out / "readout.npz")
    curves: dict[str, np.ndarray] = {}
    for ph, h in (("phase1", bal.h1), ("phase2", bal.h2)):
        curves[f"{ph}_epoch"] = h["epoch"]
        for k, v in _curve_stats(h).items():
            curves[f"{ph}_{k}"] = v
        for n in MEASURES:
            curves[f"{ph}_live_{n}"] = h[n][:, bal.live]
    histories = {**codes.histories, "STSa": stsa_history}
    for area, hist in histories.items():
        for key in ("wd", "entropy", "qe", "te", "sigma"):
            curves[f"{area}_{key}"] = np.array([e[key] for e in hist])
    curves["phase1_match_yF"] = bal.phase1_match["yF"][bal.live].astype(np.uint8)
    curves["phase1_match_xB"] = bal.phase1_match["xB"][bal.live].astype(np.uint8)
    save_npz(
        out / "curves.npz",
        CURVES_KIND,
        CURVES_VERSION,
        curves,
        {"live_net": bal.live, "train_rows": train.tolist(), "bal_rows": bal.rows1.tolist()},
    )


def run_metrics(
    mind: Mind,
    ds: GraspDataset,
    train: np.ndarray,
    test: np.ndarray,
    bal: Level3,
    P: dict,
    profile: str,
    seed: int,
) -> dict:
    """metrics.json: every measure of the run (pipeline.evaluate), with the statistics over
    all trained BAL nets, which the run's files cannot give again."""
    codes = Codes(mind, ds)
    run = {
        "profile": profile,
        "seed": int(seed),
        "dataset_source": ds.meta.get("source", "unknown"),
        "instances": int(len(ds)),
        "train": int(len(train)),
        "heldout": int(len(test)),
    }
    metrics = {"run": run}
    metrics.update(evaluate_mind(mind, ds, train, test, codes))
    stats_ = {
        "nets": bal.bal.n_nets,
        "live_net": bal.live,
        "selection": SELECTION,
        "lam": bal.bal.lam,
        "n_h": bal.bal.n_h,
        "prune": P["bal.prune"],
        "phase2_views": [PERSPECTIVES[v] for v in bal.views2],
        "train_instances": {"phase1": int(len(bal.rows1)), "phase2": int(len(bal.rows2))},
    }
    for ph in ("phase1", "phase2"):
        entry = assoc_stats(bal.ev[ph]["train"])
        entry["epochs"] = P[f"bal.{ph}_epochs"]
        if "heldout" in bal.ev[ph]:
            entry["heldout"] = assoc_stats(bal.ev[ph]["heldout"])
        stats_[ph] = entry
    stats_["phase1"]["converged"] = _converged(bal.h1)
    stats_["phase2"]["self_view"] = assoc_stats(bal.ev["phase2"]["self_view"])
    stats_["train_recognition_per_net"] = [float(r) for r in bal.rec_train]
    stats_["live"] = metrics["bal"]["live"]
    metrics["bal"] = stats_
    metrics["mirror"]["nets"] = {
        name: _mirror_over_nets(bal.bal, codes, rows, mind.readout, mind.f5.k)
        for name, rows in (("train", train), ("heldout", test))
        if len(rows)
    }
    return metrics


def train_run(
    dataset: GraspDataset,
    out: str | os.PathLike,
    params: dict[str, Any],
    seed: int,
    *,
    command: str,
    source: dict[str, Any],
    profile: str,
    force: bool = False,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
    report: bool = True,
    prepared: bool = False,
) -> RunDir:
    """Train levels 2-4 on ``dataset`` into the run directory ``out`` (see the module
    docstring); returns the RunDir. ``source`` describes where the dataset came from (kind,
    path, sha256), ``command`` the exact command line; both go into run.json.
    ``prepared``: ``out`` was already made ready with :func:`prepare_out` (level 1 wrote
    into it)."""
    say = log or (lambda msg: None)
    profiles.validate(params)
    out = Path(out)
    if not prepared:
        prepare_out(out, force)
    t_start = time.perf_counter()
    durations: dict[str, float] = {}
    seeds = _seeds(seed)
    P = params

    rows = _select_rows(dataset, P["split.successful_only"])
    ds = dataset.subset(rows)
    ds.meta = dict(ds.meta, used_rows_of_source=int(len(rows)), source_rows=int(len(dataset)))
    train, test = ds.split(P["split.test_fraction"], seeds["split"])
    if P["encoding.retina_fit"] == "train":
        ds = refit_retina(ds, train)
    encoding = Encoding.from_dataset(ds)
    manifest = _manifest(P, profile, seed, command, source, seeds, train, test)
    atomic_write_json(out / "run.json", manifest)
    ds.save(out / "dataset.npz")
    manifest["dataset"].update(
        run_copy_sha256=file_sha256(out / "dataset.npz"),
        instances=int(len(ds)),
        dropped_unsuccessful=int(len(dataset) - len(ds)),
        source_kind=ds.meta.get("source", "unknown"),
    )
    atomic_write_json(out / "encoding.json", encoding.to_json())
    counts = ", ".join(f"{(ds.grasp == g).sum()} {n}" for g, n in enumerate(GRASPS))
    say(f"dataset: {len(ds)} instances ({counts}); {len(train)} train, {len(test)} held out")

    codes = level2(ds, train, P, seeds, progress, say, durations)
    bal = level3(codes, ds, train, test, P, seeds, progress, say, durations)
    mind, stsa_history = level4(codes, bal, ds, train, P, seeds, encoding, progress, say, durations)
    write_models(out, mind, codes, bal, stsa_history, train)
    t0 = time.perf_counter()
    say("evaluating on the train and held-out instances")
    atomic_write_json(
        out / "metrics.json", run_metrics(mind, ds, train, test, bal, P, profile, seed)
    )
    durations["evaluate"] = time.perf_counter() - t0
    durations["total_levels_2_4"] = time.perf_counter() - t_start
    files = {n: file_sha256(out / n) for n in FILES if n != "run.json" and (out / n).exists()}
    manifest.update(status="complete", live_bal_net=bal.live, durations_s=durations, files=files)
    atomic_write_json(out / "run.json", manifest)
    rd = RunDir(out)
    if report:
        say("writing the report")
        write_report(rd)
    return rd


def _manifest(P, profile, seed, command, source, seeds, train, test) -> dict:
    return {
        "format_version": FORMAT_VERSION,
        "mns_ros_version": __version__,
        "status": "training",
        "profile": profile,
        "seed": int(seed),
        "command": command,
        "dataset": dict(source),
        "parameters": P,
        "sub_seeds": seeds,
        "split": {
            "test_fraction": P["split.test_fraction"],
            "train": train.tolist(),
            "test": test.tolist(),
            "rule": "per grasp type, a seeded random share of the instances is held out",
        },
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def command_line() -> str:
    """The command as typed (for run.json)."""

    return " ".join(shlex.quote(a) for a in [os.path.basename(sys.argv[0])] + sys.argv[1:])
