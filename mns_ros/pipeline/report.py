"""``mns report``: a run's figures in the thesis's manner and a Markdown summary that puts
its numbers beside the thesis's.

    fig5_12_winner_hits.png    winner hits of F5 and STSp by grasp type, STSp by perspective
    fig5_14_codes.png          the code dataset: motor code and its four view codes
    fig5_18_bal_phase1.png     BAL pattern match after phase 1 (green hit, blue miss, red false)
    fig5_19_bal_curves.png     BAL measures over both phases (mean and std over nets)
    fig5_20_bal_phase2.png     BAL pattern match after phase 2, every perspective
    fig5_21_stsa.png           STSa winner hits by perspective and by grasp type
    mirror_heldout.png         mirror recognition per perspective, train and held out
    summary.md                 the numbers, beside Table 5.3 and the thesis's code counts
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch, Rectangle

from ..body import GRASPS, PERSPECTIVES
from ..files import atomic_write_text
from .evaluate import Codes, evaluate_run
from .rundir import RunDir

GRASP_COLORS = ("#d62728", "#1f77b4", "#2ca02c")
VIEW_COLORS = ("#9467bd", "#ff7f0e", "#17becf", "#8c564b")
MATCH = {"hit": "#2ca02c", "miss": "#1f77b4", "false": "#d62728"}

# Table 5.3 (50 nets) and the code counts of 5.3.1.
THESIS_BAL = {
    "phase1": {
        "F": {"mse": (0.0, 0.0), "pat_succ": (1.0, 0.0), "bit_succ": (1.0, 0.0)},
        "B": {"mse": (0.0, 0.0), "pat_succ": (1.0, 0.0), "bit_succ": (1.0, 0.0)},
    },
    "phase2": {
        "F": {"mse": (0.091, 0.003), "pat_succ": (0.006, 0.005), "bit_succ": (0.905, 0.003)},
        "B": {"mse": (0.049, 0.003), "pat_succ": (0.502, 0.023), "bit_succ": (0.947, 0.004)},
    },
}
THESIS_CODES = {
    "motor": "42 of 55 (0.76; best map 14x14, k = 1)",
    "visual": "117 of 256 (0.46; best map 20x20, k = 1)",
}


def _plt():

    matplotlib.use("Agg")

    return plt


def _hits(msom, seqs, labels, n_labels) -> np.ndarray:
    """(units, n_labels): how often each unit won a step of a sequence of each label."""
    h = np.zeros((msom.n_units, n_labels))
    for s, lab in zip(seqs, labels):
        np.add.at(h[:, lab], msom.winners(s), 1)
    return h


def _hits_panel(ax, hits: np.ndarray, rows: int, cols: int, names, colors, title: str) -> None:
    """Every unit that ever won: a square coloured by the label it won most for, its side
    growing with the square root of its hits (the thesis's winner-hit maps)."""
    total = hits.sum(1)
    top = max(total.max(), 1)
    ax.set_xlim(-0.5, cols - 0.5)
    ax.set_ylim(rows - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for u in np.flatnonzero(total):
        r, c = divmod(int(u), cols)
        side = 0.2 + 0.75 * math.sqrt(total[u] / top)
        lab = int(np.argmax(hits[u]))
        purity = hits[u, lab] / total[u]
        ax.add_patch(_rect(c - side / 2, r - side / 2, side, colors[lab], 0.35 + 0.65 * purity))
    for r in range(rows + 1):
        ax.axhline(r - 0.5, color="#dddddd", lw=0.3)
    for c in range(cols + 1):
        ax.axvline(c - 0.5, color="#dddddd", lw=0.3)
    ax.set_title(title, fontsize=9)

    ax.legend(
        handles=[Patch(color=col, label=n) for n, col in zip(names, colors)],
        fontsize=6,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.01),
        ncol=len(names),
        frameon=False,
    )


def _rect(x, y, side, color, alpha):

    return Rectangle((x, y), side, side, facecolor=color, alpha=alpha, edgecolor="none")


def _code_image(ax, active, rows: int, cols: int, title: str | None = None) -> None:
    img = np.ones((rows, cols, 3))
    r, c = np.divmod(np.asarray(active, dtype=int), cols)
    img[r, c] = 0.0
    ax.imshow(img, interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=7)


def _match_image(
    ax, target: np.ndarray, output: np.ndarray, rows: int, cols: int, title: str | None = None
):
    """Green: target and output 1; blue: target 1, output 0; red: target 0, output 1."""
    t = target.astype(bool).reshape(rows, cols)
    o = output.astype(bool).reshape(rows, cols)
    img = np.ones((rows, cols, 3))
    for mask, key in ((t & o, "hit"), (t & ~o, "miss"), (~t & o, "false")):
        rgb = np.array([int(MATCH[key][i : i + 2], 16) / 255 for i in (1, 3, 5)])
        img[mask] = rgb
    ax.imshow(img, interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_color("#999999")
    if title:
        ax.set_title(title, fontsize=7)


def _sample(rows: np.ndarray, grasp: np.ndarray, per_type: int) -> np.ndarray:
    out = []
    for g in range(len(GRASPS)):
        out.extend(rows[grasp[rows] == g][:per_type])
    return np.array(out, dtype=int)


def write_report(rd: RunDir, metrics: dict | None = None) -> list[Path]:
    """Write every figure and summary.md into ``rd.report_dir``; returns the paths."""
    plt = _plt()
    rd.validate()
    out = rd.report_dir
    out.mkdir(exist_ok=True)
    mind = rd.mind()
    ds = rd.dataset()
    train, test = rd.split()
    curves = rd.curves()
    metrics = metrics if metrics is not None else evaluate_run(rd)
    codes = Codes(mind, ds)
    f5m, stspm = mind.f5.msom, mind.stsp.msom
    written = []

    def save(fig, name):
        p = out / name
        fig.savefig(p, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(p)

    # Fig. 5.12 -------------------------------------------------------------------------
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.4))
    g = ds.grasp.astype(int)
    _hits_panel(
        axes[0],
        _hits(f5m, [ds.motor[i] for i in train], g[train], 3),
        f5m.rows,
        f5m.cols,
        GRASPS,
        GRASP_COLORS,
        f"(a) F5 {f5m.rows}x{f5m.cols}: grasp types",
    )
    vis = [ds.visual[i][p] for i in train for p in range(4)]
    _hits_panel(
        axes[1],
        _hits(stspm, vis, np.repeat(g[train], 4), 3),
        stspm.rows,
        stspm.cols,
        GRASPS,
        GRASP_COLORS,
        f"(b) STSp {stspm.rows}x{stspm.cols}: grasp types",
    )
    _hits_panel(
        axes[2],
        _hits(stspm, vis, np.tile(np.arange(4), len(train)), 4),
        stspm.rows,
        stspm.cols,
        [f"{d} deg" for d in PERSPECTIVES],
        VIEW_COLORS,
        "(c) STSp: perspectives",
    )
    fig.suptitle("Winner hits on the train sequences (cf. thesis Fig. 5.12)", fontsize=10)
    save(fig, "fig5_12_winner_hits.png")

    # Fig. 5.14 -------------------------------------------------------------------------
    sample = _sample(train, g, 4)
    fig, axes = plt.subplots(
        len(sample), 5, figsize=(5 * 1.1, len(sample) * 1.1 + 0.4), squeeze=False
    )
    for r, i in enumerate(sample):
        _code_image(axes[r, 0], codes.motor[i], f5m.rows, f5m.cols, "F5" if r == 0 else None)
        axes[r, 0].set_ylabel(f"{GRASPS[g[i]]} {ds.instance[i]}", fontsize=6)
        for p, d in enumerate(PERSPECTIVES):
            _code_image(
                axes[r, p + 1],
                codes.stsp[i, p],
                stspm.rows,
                stspm.cols,
                f"STSp {d}" if r == 0 else None,
            )
    fig.suptitle(f"Code dataset, k = {mind.f5.k} / {mind.stsp.k} (cf. Fig. 5.14)", fontsize=9)
    save(fig, "fig5_14_codes.png")

    # Fig. 5.18 -------------------------------------------------------------------------
    bal_rows = np.array(curves["__meta__"].get("bal_rows", train.tolist()), dtype=int)
    pos = {int(r): j for j, r in enumerate(bal_rows)}
    yF1, xB1 = curves["phase1_match_yF"], curves["phase1_match_xB"]
    sample = _sample(bal_rows, g, 3)
    fig, axes = plt.subplots(2, len(sample), figsize=(len(sample) * 1.0 + 0.5, 2.6), squeeze=False)
    for c_, i in enumerate(sample):
        j = pos[int(i)]
        _match_image(
            axes[0, c_],
            np.isin(np.arange(stspm.n_units), codes.stsp[i, 0]),
            yF1[j],
            stspm.rows,
            stspm.cols,
            f"{GRASPS[g[i]][:4]} {ds.instance[i]}",
        )
        _match_image(
            axes[1, c_], np.isin(np.arange(f5m.n_units), codes.motor[i]), xB1[j], f5m.rows, f5m.cols
        )
    axes[0, 0].set_ylabel("F: STSp", fontsize=7)
    axes[1, 0].set_ylabel("B: F5", fontsize=7)
    fig.suptitle(
        "Live BAL net after phase 1 (green match, blue missed, red false) - cf. Fig. 5.18",
        fontsize=8,
    )
    save(fig, "fig5_18_bal_phase1.png")

    # Fig. 5.19 -------------------------------------------------------------------------
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    e1 = curves["phase1_epoch"]
    e2 = curves["phase2_epoch"]
    x = np.concatenate([e1, e2])
    for ax, m, label in zip(axes, ("mse", "pat_succ", "bit_succ"), ("MSE", "patSucc", "bitSucc")):
        for d, col in (("F", "#1f77b4"), ("B", "#d62728")):
            mean = np.concatenate([curves[f"phase1_{m}_{d}_mean"], curves[f"phase2_{m}_{d}_mean"]])
            std = np.concatenate([curves[f"phase1_{m}_{d}_std"], curves[f"phase2_{m}_{d}_std"]])
            ax.plot(x, mean, color=col, lw=1, label=f"{label}$^{d}$")
            ax.fill_between(x, mean - std, mean + std, color=col, alpha=0.2, lw=0)
        ax.axvline(e1[-1] + 0.5, color="k", lw=0.6, ls="--")
        ax.set_xlabel("epoch")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=7)
    n = metrics.get("bal", {}).get("nets", "?")
    fig.suptitle(
        f"BAL on the robot codes, phase 1 | phase 2 (mean and std over {n} nets, train set; cf. "
        "Fig. 5.19)",
        fontsize=9,
    )
    save(fig, "fig5_19_bal_curves.png")

    # Fig. 5.20 -------------------------------------------------------------------------
    sample = _sample(train, g, 2)
    fig, axes = plt.subplots(
        len(sample), 8, figsize=(8 * 1.0, len(sample) * 1.05 + 0.5), squeeze=False
    )
    for r, i in enumerate(sample):
        yF, _ = mind.expected_visual(codes.motor[i])
        tgt_m = np.isin(np.arange(f5m.n_units), codes.motor[i])
        for p, d in enumerate(PERSPECTIVES):
            _match_image(
                axes[r, p],
                tgt_m,
                codes.x_B[i, p] > 0.5,
                f5m.rows,
                f5m.cols,
                f"B from {d}" if r == 0 else None,
            )
            _match_image(
                axes[r, 4 + p],
                np.isin(np.arange(stspm.n_units), codes.stsp[i, p]),
                yF > 0.5,
                stspm.rows,
                stspm.cols,
                f"F to {d}" if r == 0 else None,
            )
        axes[r, 0].set_ylabel(f"{GRASPS[g[i]][:4]} {ds.instance[i]}", fontsize=6)
    fig.suptitle(
        "Live BAL net after phase 2: B (mirror) and F per perspective - cf. Fig. 5.20", fontsize=8
    )
    save(fig, "fig5_20_bal_phase2.png")

    # Fig. 5.21 -------------------------------------------------------------------------
    sm = mind.stsa_map
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.6))
    rows_all = np.concatenate([train, test])
    hp = np.zeros((sm.n_units, 4))
    hg = np.zeros((sm.n_units, 3))
    for i in train:
        for p in range(4):
            hp[codes.stsa_winner[i, p], p] += 1
            hg[codes.stsa_winner[i, p], g[i]] += 1
    _hits_panel(
        axes[0],
        hp,
        sm.rows,
        sm.cols,
        [f"{d} deg" for d in PERSPECTIVES],
        VIEW_COLORS,
        "(a) STSa winners by perspective",
    )
    _hits_panel(
        axes[1], hg, sm.rows, sm.cols, GRASPS, GRASP_COLORS, "(b) STSa winners by grasp type"
    )
    fig.suptitle(
        f"STSa {sm.rows}x{sm.cols}, F5 input: {metrics['stsa'].get('motor_input')} (train views; "
        "cf. Fig. 5.21)",
        fontsize=9,
    )
    save(fig, "fig5_21_stsa.png")
    del rows_all

    # mirror recognition ------------------------------------------------------------------
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    width = 0.38
    xs = np.arange(len(PERSPECTIVES))
    for off, split, col in ((-width / 2, "train", "#7f7f7f"), (width / 2, "heldout", "#1f77b4")):
        mm = metrics["mirror"].get(split, {})
        if mm:
            axes[0].bar(
                xs + off,
                [mm[str(d)]["recognition"] for d in PERSPECTIVES],
                width,
                color=col,
                label=split,
            )
            axes[1].bar(
                xs + off,
                [mm[str(d)]["pat_succ"] for d in PERSPECTIVES],
                width,
                color=col,
                label=split,
            )
    for ax, t in zip(
        axes, ("grasp type recognised from the mirror code", "mirror patSucc (own motor code)")
    ):
        ax.set_xticks(xs, [f"{d} deg" for d in PERSPECTIVES])
        ax.set_ylim(0, 1.05)
        ax.axhline(1.0, color="#cccccc", lw=0.5)
        ax.set_title(t, fontsize=9)
        ax.legend(fontsize=7)
    axes[0].axhline(0.95, color="k", lw=0.6, ls=":")
    save(fig, "mirror_heldout.png")

    p = out / "summary.md"
    atomic_write_text(p, summary_markdown(rd, metrics))
    written.append(p)
    return written


def _f(x, digits=3) -> str:
    if x is None:
        return "-"
    if isinstance(x, dict):
        return f"{x['mean']:.{digits}f} ± {x['std']:.{digits}f}"
    return f"{x:.{digits}f}"


def summary_markdown(rd: RunDir, m: dict) -> str:
    man = rd.manifest()
    ds = man.get("dataset", {})
    lines = [
        f"# Run summary: {rd.path.name}",
        "",
        f"- command: `{man.get('command')}`",
        f"- profile `{man.get('profile')}`, seed {man.get('seed')}, mns_ros "
        f"{man.get('mns_ros_version')}",
        f"- dataset: {ds.get('kind', '?')} `{ds.get('path', '')}` (source: "
        f"{ds.get('source_kind', '?')}, "
        f"sha256 {str(ds.get('sha256', ''))[:12]}...), {ds.get('instances')} instances; "
        f"{m['run'].get('train')} train, {m['run'].get('heldout')} held out",
        "",
    ]
    if ds.get("source_kind") == "synthetic":
        lines += ["**Synthetic data** (mns_ros.data.synthetic, a toy arm): not robot data.", ""]
    lines += [
        "## Level 2: maps (train sequences; held out in brackets)",
        "",
        "| map | size, k, sequence code | WD | entropy (bits) | QE (input part) | TE |",
        "|---|---|---|---|---|---|",
    ]
    for area in ("F5", "STSp"):
        e = m["msom"][area]
        h = e.get("heldout", {})
        rule = {
            "last": "k-WTA of d after the last step (thesis)",
            "peak": "k-WTA of min over steps of d (peak, ours)",
        }.get(e.get("response"), "?")
        lines.append(
            f"| {area} | {e.get('rows', '?')}x{e.get('cols', '?')}, k = {e.get('k', '?')}, {rule} "
            "| "
            + " | ".join(f"{_f(e[k])} ({_f(h.get(k))})" for k in ("wd", "entropy", "qe", "te"))
            + " |"
        )
    lines += [
        "",
        "Thesis maps (Table 5.2): F5 12x12, STSp 16x16, k = 16, codes after the last step.",
        "",
    ]
    c = m["codes"]
    lines += [
        "",
        "## k-WTA codes: distinct before any pruning",
        "",
        "| codes | ours, train | ours, held out | ours, all | thesis |",
        "|---|---|---|---|---|",
        f"| motor (F5) | {_f(c['unique_motor_fraction'])} of {c['motor_codes']} | "
        f"{_f(c.get('heldout', {}).get('unique_motor_fraction'))} | "
        f"{_f(c.get('all', {}).get('unique_motor_fraction'))} | "
        f"{THESIS_CODES['motor']} |",
        f"| visual (STSp) | {_f(c['unique_visual_fraction'])} of {c['visual_codes']} | "
        f"{_f(c.get('heldout', {}).get('unique_visual_fraction'))} | "
        f"{_f(c.get('all', {}).get('unique_visual_fraction'))} | "
        f"{THESIS_CODES['visual']} |",
        "",
    ]
    b = m["bal"]
    ti = b.get("train_instances", {})
    pruned = (
        f"BAL pairs from {ti.get('phase1')} (phase 1) and {ti.get('phase2')} (phase 2) of the "
        f"{m['run'].get('train')} train instances, pruned `{b.get('prune')}` as in thesis 5.3.1"
        if b.get("prune", "none") != "none"
        else f"BAL pairs from all {m['run'].get('train')} train instances"
    )
    lines += [
        f"## Level 3: BAL beside Table 5.3 ({b.get('nets')} nets, lambda {b.get('lam')}, n_H "
        f"{b.get('n_h')}; "
        f"epochs {b['phase1'].get('epochs')} + {b['phase2'].get('epochs')}; train set)",
        "",
        pruned + ".",
        "",
        "| measure | phase 1 F | phase 1 B | phase 2 F | phase 2 B |",
        "|---|---|---|---|---|",
    ]
    for meas, label in (("mse", "MSE"), ("pat_succ", "patSucc"), ("bit_succ", "bitSucc")):
        ours = [_f(b[ph][d][meas]) for ph in ("phase1", "phase2") for d in "FB"]
        thesis = [
            f"{THESIS_BAL[ph][d][meas][0]:.3f} ± {THESIS_BAL[ph][d][meas][1]:.3f}"
            for ph in ("phase1", "phase2")
            for d in "FB"
        ]
        lines.append(f"| {label}, ours | " + " | ".join(ours) + " |")
        lines.append(f"| {label}, thesis | " + " | ".join(thesis) + " |")
    if "heldout" in b["phase2"]:
        lines += [
            "",
            "Held-out pairs (nets never saw them): "
            + ", ".join(
                f"{ph} {d} patSucc {_f(b[ph]['heldout'][d]['pat_succ'])}"
                for ph in ("phase1", "phase2")
                for d in "FB"
            ),
        ]
    conv = b["phase1"].get("converged") or {}
    if conv:
        lines += [
            "",
            f"Phase 1: {_f(conv.get('fraction'))} of the nets reached patSucc 1 in both directions"
            + (f", at epoch {_f(conv['epoch'], 0)}" if conv.get("epoch") else "")
            + ".",
        ]
    lines += [
        "",
        f"Live net: {b.get('live_net')} ({b.get('selection')}).",
        "",
        "## Mirror activity (live net): an instance's view -> STSp -> BAL backward -> F5",
        "",
        f"Binarisation: {m['mirror'].get('binarisation')}. Read-out: {m['mirror'].get('readout')}.",
        "",
        "| split | measure | " + " | ".join(f"{d} deg" for d in PERSPECTIVES) + " | all |",
        "|---|---|" + "---|" * (len(PERSPECTIVES) + 1),
    ]
    for split in ("train", "heldout"):
        mm = m["mirror"].get(split)
        if not mm:
            continue
        for meas in ("recognition", "pat_succ", "bit_succ", "overlap"):
            lines.append(
                f"| {split} | {meas} | "
                + " | ".join(_f(mm[str(d)][meas]) for d in PERSPECTIVES)
                + f" | {_f(mm['all'][meas])} |"
            )
    nets = m["mirror"].get("nets", {}).get("heldout")
    if nets:
        lines += [
            "",
            "Over all nets, held out: "
            + ", ".join(
                f"{d} deg recognition {_f(nets[str(d)]['recognition'])}" for d in PERSPECTIVES
            ),
        ]
    s = m["stsa"]
    lines += [
        "",
        f"## Level 4: STSa (F5 input: {s.get('motor_input')})",
        "",
        "| split | grasp from STSa code | perspective from STSa code (chance 0.25) | all 4 views "
        "share a winner | "
        "overlap, same grasp other view | overlap, other grasp | same STSp overlaps |",
        "|---|---|---|---|---|---|---|",
    ]
    for split in ("train", "heldout"):
        e = s.get(split)
        if not e:
            continue
        lines.append(
            f"| {split} | {_f(e['grasp_accuracy'])} | {_f(e['perspective_accuracy'])} | "
            f"{_f(e['winner_all_views_same'])} | "
            f"{_f(e['overlap']['same_grasp_other_perspective'])} | "
            f"{_f(e['overlap']['other_grasp'])} | "
            f"{_f(e['overlap_stsp']['same_grasp_other_perspective'])} / "
            f"{_f(e['overlap_stsp']['other_grasp'])} |"
        )
    lines += [
        "",
        "Figures: "
        + ", ".join(f"[{n}]({n})" for n in sorted(os.listdir(rd.report_dir)) if n.endswith(".png")),
        "",
    ]
    return "\n".join(lines)
