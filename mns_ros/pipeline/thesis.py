"""The set-up and published numbers of the thesis's BAL experiments (section 5.2), kept
free of heavy imports so the command line can show them in its help."""

from __future__ import annotations

from typing import Any

TASKS = ("encoder", "sparse", "complex")
ALGOS = ("bal", "generec")
DIRECTIONS = ("F", "B")
KEYS = ("mse", "pat_succ", "bit_succ")

# The thesis's set-up per task (5.2.1-5.2.3).
DEFAULTS: dict[str, dict[str, Any]] = {
    "encoder": {"nets": 100, "lr": 0.9, "epochs": 5000, "hidden": 2},
    "sparse": {"nets": 50, "lr": 0.2, "epochs": 2500, "hidden": 120},
    "complex": {"nets": 50, "lr": 1.0, "epochs": 2500, "hidden": 14},
}
# The thesis's published numbers (GeneRec encoder: O'Reilly 1996, as the thesis cites it).
THESIS: dict[tuple[str, str], dict[str, float]] = {
    ("encoder", "bal"): {"success_rate": 0.65},
    ("encoder", "generec"): {"success_rate": 0.90, "epochs_mean": 418},
    ("sparse", "bal"): {"pat_succ_F": 1.0, "pat_succ_B": 1.0},
    ("complex", "bal"): {"pat_succ_F": 1.0, "pat_succ_B": 0.04, "bit_succ_B": 0.86},
}
SWEEP_LRS: dict[str, tuple[float, ...]] = {
    "encoder": (0.1, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.7, 1.9, 2.0, 2.1, 2.3, 2.5),
    "sparse": (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0),
    "complex": (0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.5),
}
