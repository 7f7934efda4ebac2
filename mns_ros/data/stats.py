"""Summary of a grasp dataset: counts, success, sequence lengths, and how varied it is.

Diversity (the thesis's data were "the same action with some additional random noise",
5.3.1): for the final posture of each motor sequence (16 rescaled joint values) and the
final self-view retina frame (40 values), the spread within each grasp type (RMS distance
to the type's mean) against the distance between the type means; ``separation`` = mean
between-type distance / mean within-type spread (large: the types are distinct), and
``distinct_final_postures`` = how many final postures differ from every other by more
than 0.05 (rescaled units, RMS over the values; 1.0 = no two instances end alike).
"""
from __future__ import annotations

import numpy as np

from ..body import GRASPS
from .dataset import GraspDataset


def _diversity(finals: np.ndarray, grasp: np.ndarray) -> dict:
    out: dict = {"within_spread": {}, "between_distance": {}}
    means = {}
    for g, name in enumerate(GRASPS):
        x = finals[grasp == g]
        if len(x):
            means[name] = x.mean(axis=0)
            out["within_spread"][name] = float(np.sqrt(((x - means[name]) ** 2).sum(axis=1).mean()))
    names = list(means)
    between = []
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            d = float(np.linalg.norm(means[names[a]] - means[names[b]]))
            out["between_distance"][f"{names[a]}-{names[b]}"] = d
            between.append(d)
    within = list(out["within_spread"].values())
    out["separation"] = float(np.mean(between) / max(np.mean(within), 1e-12)) if between and within else None
    if len(finals) > 1:
        rms = np.sqrt(((finals[:, None] - finals[None]) ** 2).mean(axis=-1))
        np.fill_diagonal(rms, np.inf)
        out["distinct_final_postures"] = float((rms.min(axis=1) > 0.05).mean())
        out["nearest_neighbour_rms_median"] = float(np.median(rms.min(axis=1)))
    return out


def dataset_stats(ds: GraspDataset) -> dict:
    lengths = ds.lengths
    per = {}
    for g, name in enumerate(GRASPS):
        rows = ds.grasp == g
        L = lengths[rows]
        per[name] = dict(instances=int(rows.sum()), successful=int(ds.success[rows].sum()),
                         length_min=int(L.min()) if len(L) else 0,
                         length_mean=float(L.mean()) if len(L) else 0.0,
                         length_max=int(L.max()) if len(L) else 0)
    out = dict(instances=len(ds), sequences_visual=4 * len(ds), per_grasp=per,
               steps_total=int(lengths.sum()))
    if len(ds):
        motor_final = np.array([m[-1] for m in ds.motor], dtype=float)
        visual_final = np.array([v[0, -1] for v in ds.visual], dtype=float)
        out["motor_diversity"] = _diversity(motor_final, ds.grasp)
        out["visual_diversity_self_view"] = _diversity(visual_final, ds.grasp)
    return out


def format_stats(s: dict) -> str:
    lines = [f"{s['instances']} instances ({s['sequences_visual']} visual sequences), {s['steps_total']} steps"]
    lines.append(f"{'grasp':<10} {'n':>4} {'ok':>4} {'len min':>8} {'mean':>6} {'max':>5}")
    for g, p in s["per_grasp"].items():
        lines.append(f"{g:<10} {p['instances']:>4} {p['successful']:>4} {p['length_min']:>8} "
                     f"{p['length_mean']:>6.1f} {p['length_max']:>5}")
    for key, label in (("motor_diversity", "final posture (motor)"),
                       ("visual_diversity_self_view", "final retina frame (0 deg)")):
        if key in s:
            d = s[key]
            within = ", ".join(f"{g} {v:.3f}" for g, v in d["within_spread"].items())
            between = ", ".join(f"{k} {v:.3f}" for k, v in d["between_distance"].items())
            lines.append(f"{label}: spread within {within}; between types {between}; "
                         f"separation {d['separation']:.2f}; distinct "
                         f"{d.get('distinct_final_postures', float('nan')):.2f}")
    return "\n".join(lines)
