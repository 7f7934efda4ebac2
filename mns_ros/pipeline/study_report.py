"""The study's report: study.md (tables) and PNG figures, every number a mean with its
95 % t-interval over seeds (pipeline.study)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..body import PERSPECTIVES

METHOD_NAMES = {
    "mirror": "mirror (BAL, the model)",
    "stsp_nn": "1-NN on STSp codes",
    "retina_nn": "1-NN on raw retina",
    "backprop": "backprop visual->motor",
    "generec": "GeneRec visual->motor",
    "chance": "chance",
}
FLOORS = {"trained": 0.95, "trained_low": 0.90, "unseen": 0.80, "half": 0.95, "stable": 0.30}


def fmt(iv: dict | None) -> str:
    if not iv or iv.get("mean") is None:
        return "-"
    return f"{iv['mean']:.3f} [{iv['ci_low']:.3f}, {iv['ci_high']:.3f}]"


def _err(ivs):
    m = np.array([iv["mean"] if iv["mean"] is not None else np.nan for iv in ivs])
    lo = np.array([iv["ci_low"] if iv["ci_low"] is not None else np.nan for iv in ivs])
    hi = np.array([iv["ci_high"] if iv["ci_high"] is not None else np.nan for iv in ivs])
    return m, np.vstack([m - lo, hi - m])


def _fig_heldout(study: dict, path: Path, methods) -> None:
    degs = [str(d) for d in PERSPECTIVES]
    fig, ax = plt.subplots(figsize=(9, 4))
    w = 0.8 / len(methods)
    for j, m in enumerate(methods):
        mean, err = _err([study[m]["heldout"][d] for d in degs])
        ax.bar(np.arange(len(degs)) + j * w, mean, w, yerr=err, capsize=2, label=METHOD_NAMES[m])
    ax.axhline(FLOORS["trained"], color="k", ls=":", lw=1)
    ax.set_xticks(np.arange(len(degs)) + 0.4 - w / 2, [f"{d} deg" for d in degs])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("held-out recognition")
    ax.set_title(f"Held-out grasp recognition, {len(study['seeds'])} seeds (95 % t-intervals)")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_unseen(study: dict, path: Path) -> None:
    keys = sorted(study["unseen"], key=int)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    mean, err = _err([study["unseen"][k] for k in keys])
    ax.errorbar(
        [int(k) for k in keys], mean, yerr=err, fmt="o-", capsize=3, label="unseen (mirror)"
    )
    if "demonstrator" in study:
        d = study["demonstrator"]["mirror"]
        dk = sorted(d, key=int)
        dm, de = _err([d[k] for k in dk])
        ax.errorbar([int(k) for k in dk], dm, yerr=de, fmt="^--", capsize=3,
                    label="fresh grasps by the demonstrator arm (mirror)")  # fmt: skip
    degs = [str(d) for d in PERSPECTIVES]
    tm, te = _err([study["mirror"]["heldout"][d] for d in degs])
    ax.errorbar(list(PERSPECTIVES), tm, yerr=te, fmt="s", capsize=3, label="trained views (mirror)")
    ax.axhline(FLOORS["unseen"], color="k", ls=":", lw=1)
    ax.set_xticks(range(0, 360, 45))
    ax.set_xlabel("perspective (deg)")
    ax.set_ylabel("held-out recognition")
    ax.set_ylim(0, 1.05)
    ax.set_title("Unseen perspectives: left out of phase 2 (0-270), intermediate (45-315)")
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_early(study: dict, path: Path) -> None:
    e = study["early"]
    f = np.array(e["fractions"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for kind, ax, label in (
        ("curve", axes[0], "recognition from the mirror code"),
        ("overlap_curve", axes[1], "mirror code / own motor code overlap"),
    ):
        for d, ivs in e[kind].items():
            m, err = _err(ivs)
            ax.plot(f, m, marker="o", ms=3, label=f"{d} deg")
            ax.fill_between(f, m - err[0], m + err[1], alpha=0.2)
        ax.set_xlabel("fraction of the grasp seen")
        ax.set_ylabel(label)
        ax.set_ylim(0, 1.05)
        ax.grid(alpha=0.3)
    axes[0].axhline(FLOORS["half"], color="k", ls=":", lw=1)
    axes[0].legend(fontsize=8)
    fig.suptitle("Early recognition on held-out views (mean, 95 % t-band over seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_stsa(study: dict, path: Path) -> None:
    s = study["stsa"]
    keys = ("one_winner_fraction", "perspective_decodability", "grasp_accuracy")
    fig, ax = plt.subplots(figsize=(6, 3.4))
    m, err = _err([s[k] for k in keys])
    ax.bar(range(len(keys)), m, yerr=err, capsize=4, color=["C0", "C3", "C2"])
    ax.axhline(s["perspective_chance"], color="C3", ls=":", lw=1, label="perspective chance")
    ax.set_xticks(
        range(len(keys)), ["one winner\nacross views", "perspective\ndecodable", "grasp\nfrom STSa"]
    )
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    ax.set_title("STSa invariance, held-out instances")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(study: dict) -> str:
    degs = [str(d) for d in PERSPECTIVES]
    n = len(study["seeds"])
    L = [
        f"# Study: profile `{study['profile']}`, {n} seeds ({', '.join(map(str, study['seeds']))})",
        "",
        "Every figure: mean [95 % t-interval] over seeds; seed s sets the split, the maps, "
        "BAL and STSa. Made by `mns study` (mns_ros.pipeline.study).",
        "",
        "## Held-out recognition, mirror pathway beside baselines (same splits)",
        "",
        "| method | " + " | ".join(f"{d} deg" for d in degs) + " | all |",
        "|---|" + "---|" * (len(degs) + 1),
    ]
    for m in METHOD_NAMES:
        if m in study:
            h = study[m]["heldout"]
            L.append(
                f"| {METHOD_NAMES[m]} | " + " | ".join(fmt(h[d]) for d in degs + ["all"]) + " |"
            )
    L += [
        "",
        "Overlap of the produced motor code with the instance's own motor code (shared units / k):",
        "",
        "| method | " + " | ".join(f"{d} deg" for d in degs) + " |",
        "|---|" + "---|" * len(degs),
    ]
    for m in ("mirror", "backprop", "generec"):
        if m in study and "overlap" in study[m]:
            L.append(
                f"| {METHOD_NAMES[m]} | "
                + " | ".join(fmt(study[m]["overlap"][d]) for d in degs)
                + " |"
            )
    L += [
        "",
        f"GeneRec's lambda, chosen per seed on the train split: {study['generec'].get('lam')}.",
        "",
        "## Unseen perspectives (mirror)",
        "",
        study.get("unseen_note", ""),
        "",
        "| perspective | recognition | overlap |",
        "|---|---|---|",
    ]
    for k in sorted(study["unseen"], key=int):
        L.append(f"| {k} deg | {fmt(study['unseen'][k])} | {fmt(study['unseen_overlap'].get(k))} |")
    if "angles" in study:
        a = study["angles"]
        L += [
            "",
            f"On the fresh grasps ({a['n']} successful instances) at every angle, the "
            "trained model:",
            "",
            "| angle | mirror | 1-NN STSp (nearest trained perspective) |",
            "|---|---|---|",
        ]
        for k in sorted(a["mirror"], key=int):
            L.append(f"| {k} deg | {fmt(a['mirror'][k])} | {fmt(a['stsp_nn'][k])} |")
    if "demonstrator" in study:
        a = study["demonstrator"]
        L += [
            "",
            f"The same fresh grasps ({a['n']} successful instances) performed by the "
            "demonstrator arm standing at each angle (its own grasp in MuJoCo, seen by the "
            "robot's eye, as the live graph's camera sees it; not the turned self "
            "trajectory):",
            "",
            "| angle | mirror | overlap | 1-NN STSp (nearest trained perspective) |",
            "|---|---|---|---|",
        ]
        for k in sorted(a["mirror"], key=int):
            L.append(
                f"| {k} deg | {fmt(a['mirror'][k])} | {fmt(a['overlap'][k])} | "
                f"{fmt(a['stsp_nn'][k])} |"
            )
    e = study["early"]
    L += [
        "",
        "## Early recognition (held-out views, stepped through STSp -> BAL -> read-out)",
        "",
        f"Fraction of the grasp seen when the recognition becomes and stays right: "
        f"{fmt(e['stable_fraction'])} (share of views never stable: {fmt(e['never_stable'])}).",
        "",
        "| perspective | right at half the grasp | stable from |",
        "|---|---|---|",
    ]
    for d in degs:
        L.append(f"| {d} deg | {fmt(e['at_half'][d])} | {fmt(e['stable_fraction_by'][d])} |")
    s = study["stsa"]
    L += [
        "",
        "## STSa invariance (held-out instances)",
        "",
        f"- one winner across the four views: {fmt(s['one_winner_fraction'])}",
        f"- perspective decodable from the STSa code: {fmt(s['perspective_decodability'])} "
        f"(chance {s['perspective_chance']:.2f})",
        f"- grasp type from the STSa code: {fmt(s['grasp_accuracy'])}",
        "",
    ]
    if "stsa_variants" in study:
        L += [
            "STSa trained again on the same maps, BAL and codes, one setting changed:",
            "",
            "| STSa | one winner across views | perspective decodable | grasp from STSa |",
            "|---|---|---|---|",
            f"| as the profile | {fmt(s['one_winner_fraction'])} | "
            f"{fmt(s['perspective_decodability'])} | {fmt(s['grasp_accuracy'])} |",
        ]
        n = len(study["seeds"])
        for name, v in study["stsa_variants"].items():
            if v.get("errors") and len(v["errors"]) == n:
                L.append(f"| `stsa.{name}` | failed on every seed: {v['errors'][0]} | | |")
                continue
            failed = f" (failed on {len(v['errors'])} of {n} seeds)" if v.get("errors") else ""
            L.append(
                f"| `stsa.{name}`{failed} | {fmt(v['one_winner_fraction'])} | "
                f"{fmt(v['perspective_decodability'])} | {fmt(v['grasp_accuracy'])} |"
            )
        L.append("")
    L += [
        "## BAL on the train split (mean over nets, then over seeds)",
        "",
    ]
    for k, iv in study["bal"].items():
        L.append(f"- {k}: {fmt(iv)}")
    if "prune_readings" in study:
        pr = study["prune_readings"]
        L.append(
            f"- train instances kept by the pruning readings of 5.3.1: motor and visual "
            f"duplicates removed (`thesis`) {fmt(pr['thesis'])}, motor duplicates only "
            f"(`motor`) {fmt(pr['motor'])}, of {fmt(pr['train'])}"
        )
    if "final" in study:
        f = study["final"]
        L += [
            "",
            f"## Frozen test set ({f['n']} fresh successful grasps, seed 7203)",
            "",
            "| angle | mirror | overlap | 1-NN STSp |",
            "|---|---|---|---|",
        ]
        for k in sorted(f["mirror"], key=int):
            L.append(
                f"| {k} deg | {fmt(f['mirror'][k])} | {fmt(f['overlap'][k])} "
                f"| {fmt(f['stsp_nn'][k])} |"
            )
    L += ["", "## Targets (issue 15)", ""]
    L += targets(study)
    L += [
        "",
        "Figures: heldout.png, unseen.png, early.png, stsa.png.",
        "",
    ]
    return "\n".join(L)


def targets(study: dict) -> list[str]:
    degs = [str(d) for d in PERSPECTIVES]
    h = study["mirror"]["heldout"]
    out = []

    def line(ok, text):
        out.append(f"- {'met' if ok else 'MISSED'}: {text}")

    means = [h[d]["mean"] for d in degs]
    lows = [h[d]["ci_low"] for d in degs]
    line(
        min(means) >= FLOORS["trained"],
        f"held-out mean >= 0.95 at every trained view (lowest {min(means):.3f})",
    )
    line(
        min(lows) >= FLOORS["trained_low"], f"interval lower bound >= 0.90 (lowest {min(lows):.3f})"
    )
    un = [study["unseen"][k]["mean"] for k in study["unseen"] if k != "0"]
    if un:
        line(
            min(un) >= FLOORS["unseen"],
            f"unseen views >= 0.80 (lowest {min(un):.3f}; 0 deg left out of this)",
        )
    half = [study["early"]["at_half"][d]["mean"] for d in degs]
    line(min(half) >= FLOORS["half"], f"with half the grasp seen >= 0.95 (lowest {min(half):.3f})")
    st = study["early"]["stable_fraction"]["mean"]
    line(st < FLOORS["stable"], f"stable recognition before 30 % of the grasp ({st:.3f})")
    return out


def write_study_report(study: dict, out: Path) -> list[Path]:
    out = Path(out)
    paths = []
    methods = [m for m in METHOD_NAMES if m in study]
    for name, fn in (
        ("heldout.png", lambda p: _fig_heldout(study, p, methods)),
        ("unseen.png", lambda p: _fig_unseen(study, p)),
        ("early.png", lambda p: _fig_early(study, p)),
        ("stsa.png", lambda p: _fig_stsa(study, p)),
    ):
        fn(out / name)
        paths.append(out / name)
    (out / "study.md").write_text(markdown(study))
    paths.append(out / "study.md")
    return paths
